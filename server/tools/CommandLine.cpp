#include "server/tools/CommandLine.h"

#include <boost/program_options/errors.hpp>
#include <boost/program_options/parsers.hpp>
#include <boost/program_options/value_semantic.hpp>

#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace glyphcast::tools {

namespace {
constexpr unsigned kHelpWidth = 100;
constexpr const char* kStray = "glyphcast-stray-argument";
}

CommandLine::CommandLine(std::string tool, std::string synopsis, std::string notes)
    : tool_(std::move(tool)), synopsis_(std::move(synopsis)), notes_(std::move(notes)), options_("options", kHelpWidth, kHelpWidth / 2) {
    options_.add_options()("help,h", "this text");
}

po::typed_value<std::string>* CommandLine::value(const char* valueName) { return po::value<std::string>()->value_name(valueName); }

po::typed_value<bool>* CommandLine::flag() { return po::bool_switch(); }

void CommandLine::parse(const std::vector<std::string>& args) {
    // No guessing of abbreviations: `--dat` is not `--data`, and a new option never changes
    // what an old command line means.
    const int style = po::command_line_style::default_style & ~po::command_line_style::allow_guessing;
    // A tool without positional arguments still takes them here, to name a stray one.
    po::options_description all(options_);
    po::positional_options_description positional = positional_;
    const bool strays = positional_.max_total_count() == 0;
    if (strays) {
        all.add_options()(kStray, po::value<std::vector<std::string>>());
        positional.add(kStray, -1);
    }
    po::parsed_options parsed(&all);
    try {
        parsed = po::command_line_parser(args).options(all).positional(positional).style(style).run();
    } catch (const po::unknown_option& e) {
        fail("unknown option " + e.get_option_name());
    } catch (const po::invalid_command_line_syntax& e) {
        if (e.kind() == po::invalid_syntax::missing_parameter) fail(e.get_option_name() + " needs a value");
        fail(e.what());
    } catch (const po::too_many_positional_options_error&) {
        fail("unexpected argument");
    } catch (const po::error& e) {
        fail(e.what());
    }
    for (const po::option& o : parsed.options) {
        if (o.string_key == kStray) fail("unexpected argument " + (o.value.empty() ? std::string() : o.value.front()));
        if (o.string_key == "help") {
            std::fputs(help().c_str(), stdout);
            std::exit(0);
        }
        std::vector<std::string>& values = values_[o.string_key];
        if (o.value.empty()) values.emplace_back();  // a flag
        for (const std::string& v : o.value) values.push_back(v);
    }
}

std::optional<std::string> CommandLine::get(const std::string& name) const {
    const auto it = values_.find(name);
    if (it == values_.end() || it->second.empty()) return std::nullopt;
    return it->second.back();
}

std::vector<std::string> CommandLine::all(const std::string& name) const {
    const auto it = values_.find(name);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
}

long CommandLine::integer(const std::string& name, long lo, long hi, long fallback) const {
    const std::optional<std::string> v = get(name);
    if (!v) return fallback;
    char* end = nullptr;
    const long n = std::strtol(v->c_str(), &end, 10);
    if (v->empty() || *end || n < lo || n > hi) fail("--" + name + " needs an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
    return n;
}

double CommandLine::number(const std::string& name, double lo, double hi, double fallback) const {
    const std::optional<std::string> v = get(name);
    if (!v) return fallback;
    char* end = nullptr;
    const double n = std::strtod(v->c_str(), &end);
    if (v->empty() || *end || !(n >= lo && n <= hi)) {
        char range[64];
        std::snprintf(range, sizeof range, "[%g, %g]", lo, hi);
        fail("--" + name + " needs a number in " + range);
    }
    return n;
}

void CommandLine::size(const std::string& name, int maxSide, int& width, int& height) const {
    const std::optional<std::string> v = get(name);
    if (!v) return;
    const std::size_t x = v->find('x');
    char* end = nullptr;
    const long w = x == std::string::npos ? 0 : std::strtol(v->c_str(), &end, 10);
    const bool wOk = x != std::string::npos && x > 0 && end == v->c_str() + x;
    const long h = wOk ? std::strtol(v->c_str() + x + 1, &end, 10) : 0;
    if (!wOk || x + 1 >= v->size() || *end || w < 1 || h < 1 || w > maxSide || h > maxSide)
        fail("--" + name + " needs WxH with 1.." + std::to_string(maxSide) + " pixels each, got \"" + *v + "\"");
    width = static_cast<int>(w);
    height = static_cast<int>(h);
}

std::string CommandLine::help() const {
    std::ostringstream out;
    out << synopsis_;
    if (!synopsis_.empty() && synopsis_.back() != '\n') out << '\n';
    out << '\n' << options_;
    if (!notes_.empty()) out << '\n' << notes_ << (notes_.back() == '\n' ? "" : "\n");
    return out.str();
}

void CommandLine::fail(const std::string& message) const {
    std::fprintf(stderr, "%s: %s\n(see %s --help)\n", tool_.c_str(), message.c_str(), tool_.c_str());
    std::exit(2);
}

} // namespace glyphcast::tools