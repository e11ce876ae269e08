#include "renderer/data/TextFormats.h"

#include "renderer/data/Compressed.h"
#include "renderer/data/Elements.h"
#include "renderer/data/MappedFile.h"
#include "renderer/data/ParallelText.h"
#include "renderer/data/TextScan.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>

namespace glyphcast::data {
namespace {

using text::LineCursor;

// Assigns type indices to element or species names in order of first appearance.
class ElementTyper {
public:
    ElementTyper(float lengthScale, const LineCursor& cursor) : scale_(lengthScale), cursor_(cursor) {}
    std::uint8_t typeOf(std::string_view name) {
        auto it = index_.find(name);
        if (it != index_.end()) return it->second;
        if (types_.size() == 256) cursor_.fail("more than 256 distinct element names");
        const auto t = static_cast<std::uint8_t>(types_.size());
        index_.emplace(std::string(name), t);
        types_.push_back(typeForElementName(name, types_.size(), scale_));
        return t;
    }
    std::vector<ParticleType> takeTypes() { return std::move(types_); }

private:
    float scale_;
    const LineCursor& cursor_;
    std::map<std::string, std::uint8_t, std::less<>> index_;
    std::vector<ParticleType> types_;
};

void finishSet(ParticleSet& set, std::vector<ParticleType> types, const LoadOptions& options) {
    if (set.attribute) set.attribute->finishRange();
    set.types = types.empty() ? std::vector<ParticleType>{ParticleType{}} : std::move(types);
    if (set.typeIds.empty() && set.types.size() > 1) set.types.resize(1);
    if (options.radius)
        for (ParticleType& t : set.types) t.radius = *options.radius;
    set.compactTypes();
    set.checkInvariants();
}

// Where a frame of a counted text format (XYZ, GRO) starts, and how many atoms it holds.
struct CountedFrame {
    std::size_t offset;
    std::uint64_t line;
    std::uint64_t atoms;
    std::size_t end = 0;  // XYZ: the end of its atom lines
};

void requireNoColourBy(const LoadOptions& options, const std::string& source, const std::vector<std::string>& known) {
    if (options.colourBy.empty()) return;
    if (std::find(known.begin(), known.end(), options.colourBy) != known.end()) return;
    throw DataError(source, "", "cannot colour by \"" + options.colourBy + "\": no such column");
}

std::string_view firstLines(std::string_view head, int n, std::vector<std::string_view>& lines) {
    lines.clear();
    std::size_t pos = 0;
    while (static_cast<int>(lines.size()) < n && pos < head.size()) {
        std::size_t nl = head.find('\n', pos);
        if (nl == std::string_view::npos) nl = head.size();
        std::string_view l = head.substr(pos, nl - pos);
        if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
        lines.push_back(l);
        pos = nl + 1;
    }
    return head;
}

// ---------------------------------------------------------------------------------------- XYZ

struct XyzColumn {
    std::string name;
    char kind;      // 'S' string, 'R' real, 'I' integer, 'L' logical
    int count;
    int first;      // first token index
};

// key=value pairs of an extended XYZ comment line; values may be "quoted".
std::map<std::string, std::string> parseKeyValues(std::string_view s) {
    std::map<std::string, std::string> kv;
    std::size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && text::isSpace(s[i])) ++i;
        const std::size_t keyStart = i;
        while (i < s.size() && s[i] != '=' && !text::isSpace(s[i])) ++i;
        std::string key(s.substr(keyStart, i - keyStart));
        if (i >= s.size() || s[i] != '=') {
            if (!key.empty()) kv.emplace(key, "");
            continue;
        }
        ++i;
        std::string value;
        if (i < s.size() && (s[i] == '"' || s[i] == '\'')) {
            const char quote = s[i++];
            const std::size_t start = i;
            while (i < s.size() && s[i] != quote) ++i;
            value = std::string(s.substr(start, i - start));
            if (i < s.size()) ++i;
        } else {
            const std::size_t start = i;
            while (i < s.size() && !text::isSpace(s[i])) ++i;
            value = std::string(s.substr(start, i - start));
        }
        kv[key] = value;
    }
    return kv;
}

// Parses "species:S:1:pos:R:3:..."; empty on a malformed spec.
std::vector<XyzColumn> parseProperties(std::string_view spec) {
    std::vector<XyzColumn> cols;
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= spec.size(); ++i)
        if (i == spec.size() || spec[i] == ':') {
            parts.emplace_back(spec.substr(start, i - start));
            start = i + 1;
        }
    if (parts.size() % 3 != 0) return {};
    int token = 0;
    for (std::size_t i = 0; i < parts.size(); i += 3) {
        int count = 0;
        if (parts[i + 1].size() != 1 || !text::parseNumber(std::string_view(parts[i + 2]), count) || count < 1 || count > 64) return {};
        cols.push_back({parts[i], parts[i + 1][0], count, token});
        token += count;
    }
    return cols;
}

class XyzSource final : public ParticleSource {
public:
    explicit XyzSource(const std::string& path) : file_(path) {
        if (const Compression c = compressionOf(file_.view().substr(0, 4)); c != Compression::None) {
            z_ = std::make_unique<CompressedText>(file_, c);
            text::StreamCursor cur = z_->scan();
            index(cur, std::numeric_limits<std::uint64_t>::max());
        } else {
            LineCursor cur(file_.view(), path);
            index(cur, file_.size());
        }
        if (frames_.empty()) throw DataError(path, "", "no frames: not an XYZ file");
    }

    // Every frame's place; `textSize` bounds the atom count a frame can claim (unknown for a
    // compressed text: its lines are counted as they are read).
    template <class Cursor>
    void index(Cursor& cur, std::uint64_t textSize) {
        const std::string& path = file_.path();
        while (!cur.atEnd()) {
            const std::size_t offset = cur.offset();
            const std::uint64_t firstLine = cur.lineNumber() + 1;
            const std::string_view countLine = text::trim(cur.next());
            if (countLine.empty()) {
                if (cur.atEnd()) break;
                cur.fail("expected the atom count of a frame, found an empty line");
            }
            std::uint64_t n = 0;
            if (!text::parseNumber(countLine, n)) cur.fail("expected the atom count of a frame, found \"" + std::string(countLine.substr(0, 40)) + "\"");
            const std::uint64_t remaining = textSize - cur.offset();
            if (n > remaining / 8 + (remaining % 8 + 1) / 8)  // (remaining + 1) / 8 without overflow: "H 0 0 0\n" is the shortest atom line
                cur.fail("frame claims " + std::to_string(n) + " atoms but the rest of the file (" + std::to_string(remaining) + " bytes) cannot hold them");
            const std::string_view comment = cur.expect("the comment line");
            if (frames_.empty()) firstComment_ = std::string(comment);
            if (!cur.skip(n)) throw DataError(path, DataError::line(cur.lineNumber()), "file ends inside a frame of " + std::to_string(n) + " atoms");
            frames_.push_back({static_cast<std::size_t>(offset), firstLine, n, static_cast<std::size_t>(cur.offset())});
        }
    }

    std::string name() const override { return file_.path(); }
    std::string format() const override { return "xyz"; }
    std::size_t frameCount() const override { return frames_.size(); }

    std::vector<std::string> attributeNames() const override {
        // An accessor, so it does not throw: a malformed (or since changed) header offers no
        // columns, and loading the frame says what is wrong with it. Found by fuzz-loaders.
        try {
            const LineCursor cur(firstComment_, name(), 0, frames_[0].line + 1);
            std::vector<std::string> names;
            for (const XyzColumn& c : columns(firstComment_, cur))
                if (c.count == 1 && (c.kind == 'R' || c.kind == 'I') && c.name != "radius") names.push_back(c.name);
            return names;
        } catch (const DataError&) {
            return {};
        }
    }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame >= frames_.size()) throw DataError(name(), "", "frame " + std::to_string(frame) + " does not exist (the file has " + std::to_string(frames_.size()) + ")");
        file_.requireIntact();
        requireNoColourBy(options, name(), attributeNames());
        const CountedFrame& f = frames_[frame];
        // The frame's text: the map with offsets into it, or decompressed with offsets from its start.
        std::string inflated;
        std::string_view body = file_.view();
        std::size_t base = 0;
        if (z_) {
            z_->read(f.offset, f.end, inflated, text::parseThreads(options.threads, f.end - f.offset));
            body = inflated;
            base = f.offset;
        }
        LineCursor cur(body, name(), f.offset - base, f.line);
        cur.next();
        const std::vector<XyzColumn> cols = columns(cur.next(), cur);
        int species = -1, pos = -1, radius = -1, attribute = -1;
        std::size_t tokens = 0;
        for (const XyzColumn& c : cols) {
            if ((c.name == "species" || c.name == "element") && c.kind == 'S') species = c.first;
            else if (c.name == "pos" && c.kind == 'R' && c.count == 3) pos = c.first;
            else if (c.name == "radius" && c.kind == 'R' && c.count == 1) radius = c.first;
            else if (c.name == options.colourBy && c.count == 1) attribute = c.first;
            tokens += static_cast<std::size_t>(c.count);
        }
        if (pos < 0) cur.fail("Properties has no pos:R:3 column");
        const bool keepRadius = radius >= 0 && options.perParticleRadius && !options.radius;

        const Columns c{species, pos, radius, attribute, tokens, keepRadius, options.colourBy, options.keepKeys};
        ParticleSet set;
        // Far from (0, 0, 0) (beyond 1e3), the first kept atom's rounded position becomes the
        // set's origin and positions are kept relative to it, at full float precision. A rank
        // reading its share finds the same origin: the frame's first lines are read by all.
        set.origin = originOf(cur, f.atoms, c);
        // One rank's share of the atom lines (uncompressed files: a compressed one is read whole).
        const bool sharing = options.share && !z_;
        const text::LineRange read =
            text::linesToRead(body, {cur.offset(), f.end - base, 0, cur.lineNumber() + 1, f.atoms}, sharing ? options.share : std::nullopt);
        const std::size_t textFrom = read.offset, textTo = read.end;
        const std::uint64_t firstLine = read.firstLine, lines = read.lines;
        set.positions.resize(lines);
        if (species >= 0) set.typeIds.resize(lines);
        if (keepRadius) set.radii.resize(lines);
        if (options.keepKeys) set.keys.resize(lines);
        if (attribute >= 0) {
            set.attribute = ParticleAttribute::accumulating(options.colourBy);
            set.attribute->values.resize(lines);
        }
        // Runs of whole lines on every core, each into its slice; then closed up and the runs'
        // species merged in order of first appearance (the set one pass would read).
        const std::vector<text::LineRange> runs =
            text::splitLines(body, textFrom, textTo, firstLine, lines, text::parseThreads(options.threads, textTo - textFrom));
        std::vector<Run> results(runs.size());
        text::ProgressTicker ticker(options.progress, z_ ? body.size() : file_.size(), options.progressThresholdBytes);
        text::runParts(static_cast<unsigned>(runs.size()), [&](unsigned r) { parseRun(body, runs[r], c, set, results[r], r == 0 ? &ticker : nullptr, runs.size()); });
        ticker.finish();
        ElementTyper typer(1.0f, cur);
        std::size_t kept = 0;
        for (std::size_t r = 0; r < runs.size(); ++r) {
            const Run& res = results[r];
            std::array<std::uint8_t, 256> remap{};
            for (std::size_t i = 0; i < res.species.names().size(); ++i) remap[i] = typer.typeOf(res.species.names()[i]);
            const std::size_t from = runs[r].firstIndex;
            if (species >= 0)
                for (std::size_t i = from; i < from + res.kept; ++i) set.typeIds[i] = remap[set.typeIds[i]];
            set.moveParticles(from, kept, res.kept);
            kept += res.kept;
            set.skippedNonFinite += res.skipped;
            if (set.attribute) {
                set.attribute->min = std::min(set.attribute->min, res.attributeMin);
                set.attribute->max = std::max(set.attribute->max, res.attributeMax);
            }
        }
        set.truncateParticles(kept);
        if (sharing) {
            // The species table and the compaction wait for every share's.
            ShareFacts facts;
            facts.rows = lines;
            facts.namedTypes = species >= 0;
            std::vector<ParticleType> types = typer.takeTypes();
            for (const ParticleType& t : types) facts.names.push_back(t.name);
            set.types = types.empty() ? std::vector<ParticleType>{ParticleType{}} : std::move(types);
            set.share = std::move(facts);
            set.checkInvariants();
            return set;
        }
        finishSet(set, typer.takeTypes(), options);
        return set;
    }

private:
    // Where a frame's columns are (token indices, -1: absent).
    struct Columns {
        int species, pos, radius, attribute;
        std::size_t tokens;
        bool keepRadius;
        const std::string& colourBy;
        bool keepKeys;  // the places in the frame, skipped atoms counted
    };
    // What one run of a frame's atom lines gave.
    struct Run {
        std::size_t kept = 0;
        std::uint64_t skipped = 0;
        text::NameIndex species;  // by the run's own type ids
        float attributeMin = std::numeric_limits<float>::max(), attributeMax = std::numeric_limits<float>::lowest();
    };

    // The first atom kept (finite, within float's range) decides the origin: its rounded
    // position beyond 1e3 from (0, 0, 0), else none. A line that does not parse ends the search
    // (its run reports it).
    static glm::dvec3 originOf(const LineCursor& from, std::uint64_t atoms, const Columns& c) {
        LineCursor cur = from;
        std::vector<std::string_view> tok;
        for (std::uint64_t a = 0; a < atoms; ++a) {
            if (text::split(cur.next(), tok) < c.tokens) break;
            glm::dvec3 pd;
            bool ok = true;
            for (int k = 0; k < 3; ++k) ok = ok && text::parseReal(tok[static_cast<std::size_t>(c.pos + k)], pd[k]);
            float r = 0;
            if (c.radius >= 0) ok = ok && text::parseReal(tok[static_cast<std::size_t>(c.radius)], r);
            if (!ok) break;
            if (!fitsFloat(pd) || !std::isfinite(r)) continue;
            if (std::max({std::abs(pd.x), std::abs(pd.y), std::abs(pd.z)}) > 1e3) return glm::dvec3(std::round(pd.x), std::round(pd.y), std::round(pd.z));
            break;
        }
        return glm::dvec3(0.0);
    }

    void parseRun(std::string_view body, const text::LineRange& run, const Columns& c, ParticleSet& set, Run& out, text::ProgressTicker* ticker,
                  std::size_t parts) const {
        LineCursor cur(body, name(), run.offset, run.firstLine);
        std::vector<std::string_view> tok;
        std::size_t at = run.firstIndex;
        for (std::uint64_t a = 0; a < run.lines; ++a) {
            const std::size_t n = text::split(cur.next(), tok);
            if (n < c.tokens) cur.fail("expected " + std::to_string(c.tokens) + " columns, found " + std::to_string(n));
            glm::dvec3 pd;
            for (int k = 0; k < 3; ++k)
                if (!text::parseReal(tok[static_cast<std::size_t>(c.pos + k)], pd[k])) cur.fail("cannot parse \"" + std::string(tok[static_cast<std::size_t>(c.pos + k)]) + "\" as a coordinate");
            float r = 0;
            if (c.radius >= 0 && !text::parseReal(tok[static_cast<std::size_t>(c.radius)], r)) cur.fail("cannot parse the radius");
            if (!fitsFloat(pd) || !std::isfinite(r)) {
                ++out.skipped;
                continue;
            }
            set.positions[at] = glm::vec3(pd - set.origin);
            if (c.keepKeys) set.keys[at] = static_cast<std::uint32_t>(run.firstIndex + a);
            if (c.species >= 0 && !out.species.number(tok[static_cast<std::size_t>(c.species)], set.typeIds[at]))
                cur.fail("more than 256 distinct element names");
            if (c.keepRadius) set.radii[at] = r;
            if (c.attribute >= 0) {
                float v = 0;
                if (!text::parseReal(tok[static_cast<std::size_t>(c.attribute)], v)) cur.fail("cannot parse \"" + c.colourBy + "\"");
                set.attribute->values[at] = v;
                if (std::isfinite(v)) {
                    out.attributeMin = std::min(out.attributeMin, v);
                    out.attributeMax = std::max(out.attributeMax, v);
                }
            }
            ++at;
            // The first run's progress stands for all of them (they run side by side).
            if (ticker && (a & 0xffff) == 0xffff) ticker->update(run.offset + (cur.offset() - run.offset) * parts);
        }
        out.kept = at - run.firstIndex;
    }

    static std::vector<XyzColumn> columns(std::string_view comment, const LineCursor& cur) {
        const auto kv = parseKeyValues(comment);
        auto it = kv.find("Properties");
        if (it == kv.end()) it = kv.find("properties");
        if (it == kv.end()) return {{"species", 'S', 1, 0}, {"pos", 'R', 3, 1}};
        std::vector<XyzColumn> cols = parseProperties(it->second);
        if (cols.empty()) cur.fail("malformed Properties=\"" + it->second + "\"");
        return cols;
    }

    MappedFile file_;
    std::unique_ptr<CompressedText> z_;  // a gzip or zstd file: file_ holds the compressed bytes
    std::vector<CountedFrame> frames_;
    std::string firstComment_;  // the first frame's comment line (its Properties)
};

// ---------------------------------------------------------------------------------------- GRO

class GroSource final : public ParticleSource {
public:
    explicit GroSource(const std::string& path) : file_(path) {
        LineCursor cur(file_.view(), path);
        while (!cur.atEnd()) {
            const std::size_t offset = cur.offset();
            const std::uint64_t line = cur.lineNumber() + 1;
            const std::string_view title = cur.next();
            if (text::trim(title).empty() && cur.atEnd()) break;
            std::uint64_t n = 0;
            if (!text::parseNumber(text::trim(cur.expect("the atom count")), n)) cur.fail("the second line of a frame must be the atom count");
            const std::uint64_t remaining = file_.size() - cur.offset();
            if (n > (remaining + 1) / 45)  // fixed columns: at least 44 characters and a newline
                cur.fail("frame claims " + std::to_string(n) + " atoms but the rest of the file (" + std::to_string(remaining) + " bytes) cannot hold them");
            if (!cur.skip(n)) throw DataError(path, DataError::line(cur.lineNumber()), "file ends inside a frame of " + std::to_string(n) + " atoms");
            const std::size_t atomsEnd = cur.offset();
            cur.expect("the box line");
            frames_.push_back({offset, line, n, atomsEnd});
        }
        if (frames_.empty()) throw DataError(path, "", "no frames: not a .gro file");
    }

    std::string name() const override { return file_.path(); }
    std::string format() const override { return "gro"; }
    std::size_t frameCount() const override { return frames_.size(); }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame >= frames_.size()) throw DataError(name(), "", "frame " + std::to_string(frame) + " does not exist (the file has " + std::to_string(frames_.size()) + ")");
        file_.requireIntact();
        requireNoColourBy(options, name(), {});
        const auto& f = frames_[frame];
        LineCursor cur(file_.view(), name(), f.offset, f.line);
        cur.next();
        cur.next();
        ParticleSet set;
        ElementTyper typer(0.1f, cur);  // nm
        // Field width = distance between the decimal points of x and y (8 for %8.3f), from the
        // first atom line; every line is checked against it.
        std::size_t width = 0;
        if (f.atoms > 0) {
            LineCursor first = cur;
            const std::string_view line = first.next();
            const std::size_t d1 = line.find('.', 20);
            const std::size_t d2 = d1 == std::string_view::npos ? d1 : line.find('.', d1 + 1);
            if (d2 == std::string_view::npos || d2 - d1 < 4 || d2 - d1 > 20) first.fail("cannot find the coordinate columns (expected fixed-width fields from column 21)");
            width = d2 - d1;
        }
        set.positions.resize(f.atoms);
        set.typeIds.resize(f.atoms);
        if (options.keepKeys) set.keys.resize(f.atoms);  // places in the frame, skipped atoms counted
        // Runs of whole lines on every core, each into its slice, then closed up and the runs'
        // names merged in order of first appearance (the set one pass reads).
        const std::vector<text::LineRange> runs =
            text::splitLines(file_.view(), cur.offset(), f.end, cur.lineNumber() + 1, f.atoms, text::parseThreads(options.threads, f.end - cur.offset()));
        std::vector<Run> results(runs.size());
        text::ProgressTicker ticker(options.progress, file_.size(), options.progressThresholdBytes);
        text::runParts(static_cast<unsigned>(runs.size()), [&](unsigned r) { parseRun(runs[r], width, set, results[r], r == 0 ? &ticker : nullptr, runs.size()); });
        ticker.finish();
        std::size_t kept = 0;
        for (std::size_t r = 0; r < runs.size(); ++r) {
            const Run& res = results[r];
            std::array<std::uint8_t, 256> remap{};
            for (std::size_t i = 0; i < res.names.names().size(); ++i) remap[i] = typer.typeOf(res.names.names()[i]);
            const std::size_t from = runs[r].firstIndex;
            for (std::size_t i = from; i < from + res.kept; ++i) set.typeIds[i] = remap[set.typeIds[i]];
            set.moveParticles(from, kept, res.kept);
            kept += res.kept;
            set.skippedNonFinite += res.skipped;
        }
        set.truncateParticles(kept);
        finishSet(set, typer.takeTypes(), options);
        // The box line: v1(x) v2(y) v3(z) [v1(y) v1(z) v2(x) v2(z) v3(x) v3(y)], in nm.
        LineCursor boxLine(file_.view(), name(), f.end, cur.lineNumber());
        std::vector<std::string_view> tok;
        double v[9] = {};
        const std::size_t n = text::split(boxLine.next(), tok);
        bool ok = n == 3 || n == 9;
        for (std::size_t k = 0; k < n && ok; ++k) ok = text::parseNumber(tok[k], v[k]) && std::isfinite(v[k]);
        if (ok) set.cell = SimulationCell{glm::dvec3(0.0), {glm::dvec3(v[0], v[3], v[4]), glm::dvec3(v[5], v[1], v[6]), glm::dvec3(v[7], v[8], v[2])}};
        return set;
    }

private:
    // What one run of a frame's atom lines gave: element (or atom) names by run-local type id.
    struct Run {
        std::size_t kept = 0;
        std::uint64_t skipped = 0;
        text::NameIndex names;
    };

    void parseRun(const text::LineRange& run, std::size_t width, ParticleSet& set, Run& out, text::ProgressTicker* ticker, std::size_t parts) const {
        LineCursor cur(file_.view(), name(), run.offset, run.firstLine);
        std::size_t at = run.firstIndex;
        for (std::uint64_t a = 0; a < run.lines; ++a) {
            const std::string_view line = cur.next();
            if (line.size() < 20 + 3 * width) cur.fail("atom line is " + std::to_string(line.size()) + " characters, needs " + std::to_string(20 + 3 * width));
            glm::dvec3 pd;
            for (int k = 0; k < 3; ++k) {
                const std::string_view field = text::trim(line.substr(20 + static_cast<std::size_t>(k) * width, width));
                if (!text::parseReal(field, pd[k])) cur.fail("cannot parse \"" + std::string(field) + "\" as a coordinate");
            }
            if (!fitsFloat(pd)) {
                ++out.skipped;
                continue;
            }
            const std::string_view atomName = text::trim(line.substr(10, 5));
            const auto element = elementFromAtomName(atomName);
            if (!out.names.number(element ? element->symbol : atomName, set.typeIds[at])) cur.fail("more than 256 distinct element names");
            set.positions[at] = glm::vec3(pd);
            if (!set.keys.empty()) set.keys[at] = static_cast<std::uint32_t>(run.firstIndex + a);
            ++at;
            if (ticker && (a & 0xffff) == 0xffff) ticker->update(run.offset + (cur.offset() - run.offset) * parts);
        }
        out.kept = at - run.firstIndex;
    }

    MappedFile file_;
    std::vector<CountedFrame> frames_;
};

// ---------------------------------------------------------------------------------------- PDB

class PdbSource final : public ParticleSource {
public:
    explicit PdbSource(const std::string& path) : file_(path) {
        LineCursor cur(file_.view(), path);
        bool inModel = false;
        std::size_t start = 0;
        std::uint64_t startLine = 1;
        bool anyAtom = false;
        while (!cur.atEnd()) {
            const std::size_t offset = cur.offset();
            const std::string_view line = cur.next();
            if (line.substr(0, 5) == "MODEL") {
                inModel = true;
                start = cur.offset();
                startLine = cur.lineNumber() + 1;
            } else if (line.substr(0, 6) == "ENDMDL") {
                if (!inModel) cur.fail("ENDMDL without MODEL");
                frames_.push_back({start, startLine, offset});
                inModel = false;
            } else if (line.substr(0, 4) == "ATOM" || line.substr(0, 6) == "HETATM") {
                anyAtom = true;
            }
        }
        if (inModel) frames_.push_back({start, startLine, file_.size()});  // unterminated last model
        if (frames_.empty() && anyAtom) frames_.push_back({0, 1, file_.size()});
        if (frames_.empty()) throw DataError(path, "", "no ATOM or HETATM records: not a PDB file");
    }

    std::string name() const override { return file_.path(); }
    std::string format() const override { return "pdb"; }
    std::size_t frameCount() const override { return frames_.size(); }
    std::vector<std::string> attributeNames() const override { return {"bfactor", "occupancy"}; }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame >= frames_.size()) throw DataError(name(), "", "model " + std::to_string(frame) + " does not exist (the file has " + std::to_string(frames_.size()) + ")");
        file_.requireIntact();
        requireNoColourBy(options, name(), attributeNames());
        const auto& f = frames_[frame];
        LineCursor cur(file_.view().substr(0, f.end), name(), f.offset, f.line);
        ParticleSet set;
        set.positions.reserve(std::min<std::size_t>((f.end - f.offset) / 54, 1u << 26));
        if (!options.colourBy.empty()) set.attribute = ParticleAttribute::accumulating(options.colourBy);
        ElementTyper typer(1.0f, cur);
        std::uint32_t place = 0;  // of the atom records, skipped ones counted
        while (!cur.atEnd()) {
            const std::string_view line = cur.next();
            if (line.substr(0, 4) != "ATOM" && line.substr(0, 6) != "HETATM") continue;
            const std::uint32_t atom = place++;
            if (line.size() < 54) cur.fail("ATOM record is " + std::to_string(line.size()) + " characters; coordinates need columns 31-54");
            glm::dvec3 pd;
            for (int k = 0; k < 3; ++k) {
                const std::string_view field = text::trim(line.substr(30 + 8 * static_cast<std::size_t>(k), 8));
                if (!text::parseReal(field, pd[k])) cur.fail("cannot parse \"" + std::string(field) + "\" as a coordinate");
            }
            if (!fitsFloat(pd)) {
                ++set.skippedNonFinite;
                continue;
            }
            const glm::vec3 p(pd);
            std::string_view symbol = line.size() >= 78 ? text::trim(line.substr(76, 2)) : std::string_view{};
            std::optional<ElementInfo> element = symbol.empty() ? std::nullopt : findElement(symbol);
            if (!element) element = elementFromAtomName(text::trim(line.substr(12, 4)));
            set.positions.push_back(p);
            if (options.keepKeys) set.keys.push_back(atom);
            set.typeIds.push_back(typer.typeOf(element ? element->symbol : (symbol.empty() ? std::string_view("X") : symbol)));
            if (set.attribute) {
                const std::size_t col = options.colourBy == "occupancy" ? 54 : 60;
                float v = 0;
                if (line.size() < col + 6 || !text::parseReal(text::trim(line.substr(col, 6)), v)) cur.fail("record has no " + options.colourBy + " column");
                set.attribute->append(v);
            }
        }
        finishSet(set, typer.takeTypes(), options);
        return set;
    }

private:
    struct FrameIndex {
        std::size_t offset;
        std::uint64_t line;
        std::size_t end;
    };
    MappedFile file_;
    std::vector<FrameIndex> frames_;
};

bool isInteger(std::string_view s) {
    std::uint64_t v = 0;
    return text::parseNumber(text::trim(s), v);
}

} // namespace

namespace xyz {
std::unique_ptr<ParticleSource> open(const std::string& path) { return std::make_unique<XyzSource>(path); }
bool looksLike(std::string_view head) {
    std::vector<std::string_view> lines;
    firstLines(head, 3, lines);
    if (lines.size() < 2 || !isInteger(lines[0])) return false;
    if (lines[1].find("Properties=") != std::string_view::npos || lines[1].find("Lattice=") != std::string_view::npos) return true;
    if (lines.size() < 3) return true;  // "0" atoms and a comment
    std::vector<std::string_view> tok;
    if (text::split(lines[2], tok) < 4) return false;
    float v = 0;
    return !text::parseReal(tok[0], v) && text::parseReal(tok[1], v) && text::parseReal(tok[2], v) && text::parseReal(tok[3], v);
}
} // namespace xyz

namespace gro {
std::unique_ptr<ParticleSource> open(const std::string& path) { return std::make_unique<GroSource>(path); }
bool looksLike(std::string_view head) {
    std::vector<std::string_view> lines;
    firstLines(head, 3, lines);
    if (lines.size() < 3 || !isInteger(lines[1])) return false;
    const std::string_view atom = lines[2];
    return atom.size() >= 44 && isInteger(atom.substr(0, 5)) && atom.find('.', 20) != std::string_view::npos;
}
} // namespace gro

namespace pdb {
std::unique_ptr<ParticleSource> open(const std::string& path) { return std::make_unique<PdbSource>(path); }
bool looksLike(std::string_view head) {
    static constexpr std::string_view records[] = {"HEADER", "TITLE ", "COMPND", "REMARK", "ATOM  ", "HETATM", "CRYST1", "MODEL ", "EXPDTA", "AUTHOR", "KEYWDS", "SOURCE", "SEQRES"};
    for (std::string_view r : records)
        if (head.substr(0, r.size()) == r) return true;
    return false;
}
} // namespace pdb

} // namespace glyphcast::data