#pragma once

// One command-line parser for every tool (glyphcast-server, -render, -bench, -loadtest), on
// Boost.Program_options: the same --help layout, the same `--option value` and
// `--option=value` forms, the same errors ("TOOL: message", then "(see TOOL --help)", exit 2).
//
// Options are declared with Boost's builder (`value()` for an option with a value, `flag()`
// for one without) and read back as text, so each tool keeps its own checks and messages. An
// option given twice keeps its last value, as the hand-written parsers did (wrappers such as
// deploy/run.sh pass defaults first); `all()` reads a repeatable one.

#include <boost/program_options/options_description.hpp>
#include <boost/program_options/positional_options.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace glyphcast::tools {

namespace po = boost::program_options;

class CommandLine {
public:
    // `synopsis`: the usage line and what the tool does, printed by --help before the options;
    // `notes`: after them.
    explicit CommandLine(std::string tool, std::string synopsis, std::string notes = {});

    // An option that takes a value, shown as `--NAME VALUE_NAME` in --help.
    static po::typed_value<std::string>* value(const char* valueName);
    // An option without a value.
    static po::typed_value<bool>* flag();
    po::options_description_easy_init add() { return options_.add_options(); }
    // Positional arguments (by default there are none: a stray word is an error).
    po::positional_options_description& positional() { return positional_; }

    // Parses; --help or -h prints help() and exits 0; a malformed command line fails().
    void parse(const std::vector<std::string>& args);
    void parse(int argc, char** argv) { parse(std::vector<std::string>(argv + 1, argv + argc)); }

    bool has(const std::string& name) const { return values_.count(name) > 0; }
    // The last value given, if any.
    std::optional<std::string> get(const std::string& name) const;
    std::string get(const std::string& name, const std::string& fallback) const { return get(name).value_or(fallback); }
    // Every value given, in order (a repeatable option).
    std::vector<std::string> all(const std::string& name) const;
    // The last value as an integer in [lo, hi], else fails "--NAME needs an integer in LO..HI".
    long integer(const std::string& name, long lo, long hi, long fallback) const;
    // The last value as a number in [lo, hi], else fails "--NAME needs a number in [LO, HI]".
    double number(const std::string& name, double lo, double hi, double fallback) const;

    // The last value through `parser` (text to an optional T), `fallback` when absent; fails
    // with `message` when `parser` refuses it.
    template <class T, class Parse>
    T choice(const std::string& name, Parse parser, T fallback, const std::string& message) const {
        const std::optional<std::string> v = get(name);
        if (!v) return fallback;
        const auto parsed = parser(*v);
        if (!parsed) fail(message);
        return *parsed;
    }
    // The last value as WxH, each side 1..maxSide, else fails "--NAME needs WxH ...".
    void size(const std::string& name, int maxSide, int& width, int& height) const;

    std::string help() const;
    const std::string& tool() const { return tool_; }
    [[noreturn]] void fail(const std::string& message) const;

private:
    std::string tool_, synopsis_, notes_;
    po::options_description options_;
    po::positional_options_description positional_;
    std::map<std::string, std::vector<std::string>> values_;
};

} // namespace glyphcast::tools