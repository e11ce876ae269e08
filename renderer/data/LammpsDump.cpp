#include "renderer/data/LammpsDump.h"

#include "renderer/data/Compressed.h"
#include "renderer/data/Elements.h"
#include "renderer/data/MappedFile.h"
#include "renderer/data/ParallelText.h"
#include "renderer/data/TextScan.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

namespace glyphcast::data::lammps {
namespace {

using text::LineCursor;

struct BoxBounds {
    glm::dvec3 lo{0.0}, hi{1.0};
    double xy = 0, xz = 0, yz = 0;
    bool triclinic = false;
};

struct Block {
    std::uint64_t timestep = 0;
    std::optional<double> time;  // ITEM: TIME, where the dump has it
    std::uint64_t atoms = 0;
    BoxBounds box;
    std::vector<std::string> columns;
    std::size_t dataOffset = 0, dataEnd = 0;  // the atom lines' bytes
    std::uint64_t dataLine = 0;  // line number of the first atom line
};

enum class PositionKind { Wrapped, Unwrapped, Scaled, ScaledUnwrapped };

struct ColumnMap {
    int x = -1, y = -1, z = -1;
    PositionKind kind = PositionKind::Wrapped;
    int id = -1, type = -1, element = -1, radius = -1, diameter = -1;
    std::vector<std::pair<std::string, int>> scalars;  // other numeric columns
};

ColumnMap mapColumns(const std::vector<std::string>& cols) {
    ColumnMap m;
    auto find = [&](const char* name) {
        for (std::size_t i = 0; i < cols.size(); ++i)
            if (cols[i] == name) return static_cast<int>(i);
        return -1;
    };
    struct Candidate { const char *x, *y, *z; PositionKind kind; };
    static constexpr std::array<Candidate, 4> candidates = {{{"x", "y", "z", PositionKind::Wrapped},
                                                             {"xu", "yu", "zu", PositionKind::Unwrapped},
                                                             {"xs", "ys", "zs", PositionKind::Scaled},
                                                             {"xsu", "ysu", "zsu", PositionKind::ScaledUnwrapped}}};
    for (const Candidate& c : candidates) {
        const int x = find(c.x), y = find(c.y), z = find(c.z);
        if (x >= 0 && y >= 0 && z >= 0) {
            m.x = x, m.y = y, m.z = z, m.kind = c.kind;
            break;
        }
    }
    m.id = find("id");
    m.type = find("type");
    m.element = find("element");
    m.radius = find("radius");
    m.diameter = find("diameter");
    static constexpr std::array<const char*, 16> positional = {"x", "y", "z", "xu", "yu", "zu", "xs", "ys", "zs", "xsu", "ysu", "zsu", "type", "element", "radius", "diameter"};
    for (std::size_t i = 0; i < cols.size(); ++i) {
        if (std::find_if(positional.begin(), positional.end(), [&](const char* p) { return cols[i] == p; }) != positional.end()) continue;
        m.scalars.emplace_back(cols[i], static_cast<int>(i));
    }
    return m;
}

// What one run of a timestep's atom lines gave (ParticleSource::loadFrame's parallel parse).
struct RunResult {
    std::size_t kept = 0;  // particles written from the run's first index on
    std::uint64_t skipped = 0;
    std::uint32_t maxType = 0;
    std::array<double, 256> radiusSum{};
    std::array<std::uint64_t, 256> radiusCount{};
    text::NameIndex elements;  // the run's element names, by its own type ids
    float attributeMin = std::numeric_limits<float>::max(), attributeMax = std::numeric_limits<float>::lowest();
    bool keysLost = false;  // an id past 32 bits: no keys for this timestep
};

// Parses runs of one timestep's atom lines into a set sized for all of them.
struct Parser {
    const std::string& source;
    const Block& b;
    const ColumnMap& m;
    glm::dvec3 origin;
    int attributeColumn;
    bool keepRadius;
    const std::string& colourBy;
    bool keepKeys;

    void parse(std::string_view body, const text::LineRange& run, ParticleSet& set, RunResult& out, std::atomic<std::uint64_t>& bytesDone,
               text::ProgressTicker* ticker) const {
        LineCursor cur(body, source, run.offset, run.firstLine);
        std::vector<std::string_view> tok;
        const std::size_t needed = b.columns.size();
        const glm::dvec3 len = b.box.hi - b.box.lo;
        std::size_t at = run.firstIndex;
        std::size_t lastReport = run.offset;
        for (std::uint64_t a = 0; a < run.lines; ++a) {
            const std::string_view line = cur.expect("an atom line");
            if (text::split(line, tok) != needed)
                cur.fail("expected " + std::to_string(needed) + " columns, found " + std::to_string(tok.size()));
            double v[3];
            for (int k = 0; k < 3; ++k) {
                const int col = k == 0 ? m.x : k == 1 ? m.y : m.z;
                if (!text::parseReal(tok[static_cast<std::size_t>(col)], v[k]))
                    cur.fail("cannot parse \"" + std::string(tok[static_cast<std::size_t>(col)]) + "\" as a number in column " + b.columns[static_cast<std::size_t>(col)]);
            }
            glm::dvec3 p(v[0], v[1], v[2]);
            if (m.kind == PositionKind::Scaled || m.kind == PositionKind::ScaledUnwrapped)
                p = glm::dvec3(b.box.lo.x + p.x * len.x + p.y * b.box.xy + p.z * b.box.xz,
                               b.box.lo.y + p.y * len.y + p.z * b.box.yz, b.box.lo.z + p.z * len.z);
            float radius = 0;
            if (m.radius >= 0 || m.diameter >= 0) {
                const int col = m.radius >= 0 ? m.radius : m.diameter;
                if (!text::parseReal(tok[static_cast<std::size_t>(col)], radius)) cur.fail("cannot parse the radius");
                if (m.radius < 0) radius *= 0.5f;
            }
            const glm::dvec3 local = p - origin;
            if (!fitsFloat(local) || !std::isfinite(radius) || radius < 0) {
                ++out.skipped;
                continue;
            }
            std::size_t typeIndex = 0;
            if (m.element >= 0) {
                std::uint8_t id = 0;
                if (!out.elements.number(tok[static_cast<std::size_t>(m.element)], id)) cur.fail("more than 256 distinct elements");
                typeIndex = id;
                set.typeIds[at] = id;
            } else if (m.type >= 0) {
                std::uint32_t t = 0;
                if (!text::parseNumber(tok[static_cast<std::size_t>(m.type)], t) || t < 1 || t > 256)
                    cur.fail("type \"" + std::string(tok[static_cast<std::size_t>(m.type)]) + "\" is not an integer from 1 to 256");
                out.maxType = std::max(out.maxType, t);
                typeIndex = t - 1;
                set.typeIds[at] = static_cast<std::uint8_t>(t - 1);
            }
            set.positions[at] = glm::vec3(local);
            if (keepKeys) {
                std::uint64_t id = run.firstIndex + a;  // without ids: the place in the file
                if (m.id >= 0 && (!text::parseNumber(tok[static_cast<std::size_t>(m.id)], id) || id > 0xfffffffeull)) out.keysLost = true;
                set.keys[at] = static_cast<std::uint32_t>(id);
            }
            out.radiusSum[typeIndex] += radius;
            ++out.radiusCount[typeIndex];
            if (keepRadius) set.radii[at] = radius;
            if (attributeColumn >= 0) {
                float s = 0;
                if (!text::parseReal(tok[static_cast<std::size_t>(attributeColumn)], s)) cur.fail("cannot parse \"" + colourBy + "\"");
                set.attribute->values[at] = s;
                if (std::isfinite(s)) {
                    out.attributeMin = std::min(out.attributeMin, s);
                    out.attributeMax = std::max(out.attributeMax, s);
                }
            }
            ++at;
            if ((a & 0xffff) == 0xffff) {
                bytesDone += cur.offset() - lastReport;
                lastReport = cur.offset();
                if (ticker) ticker->update(bytesDone.load());
            }
        }
        out.kept = at - run.firstIndex;
    }
};

class LammpsSource final : public ParticleSource {
public:
    explicit LammpsSource(const std::string& path) : file_(path) {
        file_.adviseSequential();
        if (const Compression c = compressionOf(file_.view().substr(0, 4)); c != Compression::None) z_ = std::make_unique<CompressedText>(file_, c);
        index();
    }

    std::string name() const override { return file_.path(); }
    std::string format() const override { return "lammps"; }
    std::size_t frameCount() const override { return blocks_.size(); }
    std::vector<std::string> attributeNames() const override {
        std::vector<std::string> names;
        for (const auto& [n, i] : mapColumns(blocks_.front().columns).scalars) names.push_back(n);
        return names;
    }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame >= blocks_.size())
            throw DataError(name(), "", "timestep index " + std::to_string(frame) + " does not exist (the file has " + std::to_string(blocks_.size()) + ")");
        if (broken_) throw *broken_;
        file_.requireIntact();
        const Block& b = blocks_[frame];
        const ColumnMap m = mapColumns(b.columns);
        // The atom lines: in the map, or decompressed (on every core where checkpoints allow).
        std::string inflated;
        std::string_view body = file_.view();
        std::size_t textFrom = b.dataOffset, textTo = b.dataEnd;
        if (z_) {
            z_->read(b.dataOffset, b.dataEnd, inflated, text::parseThreads(options.threads, b.dataEnd - b.dataOffset));
            body = inflated;
            textFrom = 0;
            textTo = inflated.size();
        }
        // One rank's share of the lines (uncompressed dumps: a compressed one is read whole).
        const bool sharing = options.share && !z_;
        const text::LineRange read = text::linesToRead(body, {textFrom, textTo, 0, b.dataLine, b.atoms}, sharing ? options.share : std::nullopt);
        textFrom = read.offset;
        textTo = read.end;
        const std::uint64_t firstLine = read.firstLine, lines = read.lines;
        LineCursor cur(body, name(), textFrom, b.dataLine);
        if (m.x < 0) cur.fail("ITEM: ATOMS has no position columns (x y z, xu yu zu, xs ys zs or xsu ysu zsu)", b.dataLine - 1);
        int attributeColumn = -1;
        if (!options.colourBy.empty()) {
            for (const auto& [n, i] : m.scalars)
                if (n == options.colourBy) attributeColumn = i;
            if (attributeColumn < 0) throw DataError(name(), "", "cannot colour by \"" + options.colourBy + "\": no such column in ITEM: ATOMS");
        }
        const bool keepRadius = (m.radius >= 0 || m.diameter >= 0) && options.perParticleRadius && !options.radius;

        ParticleSet set;
        // A box centred far from (0, 0, 0) (beyond 1e3) gets its rounded centre as the set's
        // origin: positions are parsed in double and stored relative to it, so float32 keeps
        // its precision (docs/ACCURACY.md, hard cases).
        const glm::dvec3 boxCentre = (b.box.lo + b.box.hi) * 0.5;
        if (std::max({std::abs(boxCentre.x), std::abs(boxCentre.y), std::abs(boxCentre.z)}) > 1e3)
            set.origin = glm::dvec3(std::round(boxCentre.x), std::round(boxCentre.y), std::round(boxCentre.z));
        set.cell = SimulationCell{b.box.lo, {glm::dvec3(b.box.hi.x - b.box.lo.x, 0, 0), glm::dvec3(b.box.xy, b.box.hi.y - b.box.lo.y, 0),
                                              glm::dvec3(b.box.xz, b.box.yz, b.box.hi.z - b.box.lo.z)}};
        const bool typed = m.type >= 0 || m.element >= 0;
        set.positions.resize(lines);
        if (typed) set.typeIds.resize(lines);
        if (keepRadius) set.radii.resize(lines);
        if (options.keepKeys) set.keys.resize(lines);
        if (attributeColumn >= 0) {
            set.attribute = ParticleAttribute::accumulating(options.colourBy);
            set.attribute->values.resize(lines);
        }

        // Every core parses a run of the lines into its slice of the arrays; the slices are
        // then closed up over the particles skipped, and the runs' element names merged.
        const std::vector<text::LineRange> runs =
            text::splitLines(body, textFrom, textTo, firstLine, lines, text::parseThreads(options.threads, textTo - textFrom));
        std::vector<RunResult> results(runs.size());
        std::atomic<std::uint64_t> bytesDone{0};
        text::ProgressTicker ticker(options.progress, z_ ? body.size() : file_.size(), options.progressThresholdBytes);
        const Parser parser{name(), b, m, set.origin, attributeColumn, keepRadius, options.colourBy, options.keepKeys};
        text::runParts(static_cast<unsigned>(runs.size()), [&](unsigned r) {
            parser.parse(body, runs[r], set, results[r], bytesDone, r == 0 ? &ticker : nullptr);
        });
        ticker.finish();

        // Elements: the runs' names in order of first appearance, as one pass would number them.
        text::NameIndex elements;
        std::uint64_t kept = 0;
        bool keysLost = false;
        std::uint32_t maxType = 0;
        std::array<double, 256> radiusSum{};
        std::array<std::uint64_t, 256> radiusCount{};
        for (std::size_t r = 0; r < runs.size(); ++r) {
            RunResult& res = results[r];
            std::array<std::uint8_t, 256> remap{};
            bool identity = true;
            const std::vector<std::string>& runNames = res.elements.names();
            for (std::size_t i = 0; i < runNames.size(); ++i) {
                if (!elements.number(runNames[i], remap[i])) throw DataError(name(), "", "more than 256 distinct elements");
                identity = identity && remap[i] == i;
            }
            const std::size_t from = runs[r].firstIndex;
            if (m.element >= 0 && !identity)
                for (std::size_t i = from; i < from + res.kept; ++i) set.typeIds[i] = remap[set.typeIds[i]];
            set.moveParticles(from, kept, res.kept);  // close up over the particles skipped before this run
            kept += res.kept;
            keysLost = keysLost || res.keysLost;
            set.skippedNonFinite += res.skipped;
            maxType = std::max(maxType, res.maxType);
            for (std::size_t t = 0; t < 256; ++t) {
                const std::size_t global = m.element >= 0 && t < runNames.size() ? remap[t] : t;
                radiusSum[global] += res.radiusSum[t];
                radiusCount[global] += res.radiusCount[t];
            }
            if (set.attribute) {
                set.attribute->min = std::min(set.attribute->min, res.attributeMin);
                set.attribute->max = std::max(set.attribute->max, res.attributeMax);
            }
        }
        set.truncateParticles(kept);
        if (keysLost) set.keys = {};
        set.keysAreIds = !set.keys.empty() && m.id >= 0;
        if (set.attribute && !sharing) set.attribute->finishRange();

        const float defaultRadius = defaultRadius_;
        set.types.clear();
        if (m.element >= 0) {
            for (std::size_t i = 0; i < elements.names().size(); ++i) set.types.push_back(typeForElementName(elements.names()[i], i, 1.0f));
        } else {
            const std::uint32_t count = std::max<std::uint32_t>(maxType, 1);
            for (std::uint32_t t = 0; t < count; ++t)
                set.types.push_back(ParticleType{"type " + std::to_string(t + 1), defaultRadius, categoricalColour(t)});
        }
        if (set.types.empty()) set.types.push_back(ParticleType{"type 1", defaultRadius, categoricalColour(0)});
        if (sharing) {
            // The type table, its radii and the compaction wait for every share's.
            ShareFacts facts;
            facts.rows = lines;
            facts.namedTypes = m.element >= 0;
            if (facts.namedTypes) facts.names = elements.names();
            facts.keysLost = keysLost;
            if (m.radius >= 0 || m.diameter >= 0) {
                facts.radiusSum.assign(radiusSum.begin(), radiusSum.begin() + static_cast<std::ptrdiff_t>(set.types.size()));
                facts.radiusRows.assign(radiusCount.begin(), radiusCount.begin() + static_cast<std::ptrdiff_t>(set.types.size()));
            }
            set.share = std::move(facts);
            set.checkInvariants();
            return set;
        }
        if (m.radius >= 0 || m.diameter >= 0)
            for (std::size_t t = 0; t < set.types.size(); ++t)
                if (radiusCount[t]) set.types[t].radius = static_cast<float>(radiusSum[t] / static_cast<double>(radiusCount[t]));
        if (options.radius)
            for (ParticleType& t : set.types) t.radius = *options.radius;
        set.compactTypes();
        set.checkInvariants();
        return set;
    }

    FrameLabel frameLabel(std::size_t frame) const override {
        FrameLabel label;
        if (frame >= blocks_.size()) return label;
        label.step = blocks_[frame].timestep;
        label.time = blocks_[frame].time;
        return label;
    }

    // A gzip dump is followed from the inflate checkpoint before its last complete timestep, a
    // zstd one from a reader a load paused there (else from its start: its one frame has no
    // other way in).
    bool followable() const override { return true; }

    std::size_t refresh() override {
        if (broken_) throw *broken_;
        if (z_) return refreshCompressed();
        try {
            if (!file_.grow()) return 0;
            // What was indexed must still be there: a run restarted into the same file rewrites it.
            if (file_.hash(fingerprintAt(), indexedEnd_ - fingerprintAt()) != fingerprint_)
                throw DataError(name(), "", "the file was rewritten since it was read (its first " + std::to_string(indexedEnd_) +
                                                " bytes changed); open the data set again");
        } catch (const DataError& e) {
            broken_ = e;
            throw;
        }
        const std::size_t before = blocks_.size();
        indexFrom(indexedEnd_, indexedLine_);
        return blocks_.size() - before;
    }

private:
    static constexpr std::size_t kFingerprintBytes = 4096;

    // Complete timesteps from a decompressing scan; the last one's end is kept to resume from.
    void indexStream(text::StreamCursor& cur) {
        pending_.reset();
        while (std::optional<Block> b = readBlock(cur, std::numeric_limits<std::uint64_t>::max())) {
            blocks_.push_back(std::move(*b));
            indexedEnd_ = cur.offset();
            indexedLine_ = cur.lineNumber() + 1;
        }
        fingerprint_ = z_->resumeFingerprint(indexedEnd_);
    }

    std::size_t refreshCompressed() {
        try {
            if (!file_.grow()) return 0;
            if (z_->resumeFingerprint(indexedEnd_) != fingerprint_)
                throw DataError(name(), "", "the file was rewritten since it was read (the compressed bytes before its last timestep changed); open the data set again");
        } catch (const DataError& e) {
            broken_ = e;
            throw;
        }
        const std::size_t before = blocks_.size();
        text::StreamCursor cur = z_->resume(indexedEnd_, indexedLine_);
        indexStream(cur);
        return blocks_.size() - before;
    }
    std::size_t fingerprintAt() const { return indexedEnd_ > kFingerprintBytes ? indexedEnd_ - kFingerprintBytes : 0; }

    // Every complete timestep from the start of the file; one still being written (or cut
    // short) at the end is left for refresh(), unless it is the only one: then its error.
    void index() {
        if (z_) {
            text::StreamCursor cur = z_->scan();
            indexStream(cur);
        } else {
            indexFrom(0, 1);
        }
        if (blocks_.empty()) {
            if (pending_) throw *pending_;
            throw DataError(name(), "", "no ITEM: ATOMS section: not a LAMMPS dump");
        }
        const Block& first = blocks_.front();
        const glm::dvec3 len = first.box.hi - first.box.lo;
        const double volume = len.x * len.y * len.z;
        defaultRadius_ = first.atoms > 0 && volume > 0
                             ? static_cast<float>(0.56 * std::cbrt(volume / static_cast<double>(first.atoms)))
                             : 0.5f;
    }

    // Indexes the timesteps that start at `offset` (line `line`), over whole lines only (a line
    // without its newline may still be being written); a file indexed before read to its
    // end. The end of the last complete timestep is kept for the next call.
    void indexFrom(std::size_t offset, std::uint64_t line) {
        const std::string_view whole = file_.view();
        std::size_t end = whole.rfind('\n');
        end = end == std::string_view::npos || end < offset ? offset : end + 1;
        // A file that does not end with a newline (written by hand, finished) is read whole
        // when nothing else makes a timestep of it.
        if (blocks_.empty() && end < whole.size()) {
            LineCursor probe(whole.substr(0, end), name(), offset, line);
            pending_.reset();
            if (!readBlock(probe, whole.size())) end = whole.size();
        }
        LineCursor cur(whole.substr(0, end), name(), offset, line);
        pending_.reset();
        while (std::optional<Block> b = readBlock(cur, whole.size())) {
            blocks_.push_back(std::move(*b));
            indexedEnd_ = cur.offset();
            indexedLine_ = cur.lineNumber() + 1;
        }
        fingerprint_ = file_.hash(fingerprintAt(), indexedEnd_ - fingerprintAt());
    }

    // The next timestep's headers, its atom lines skipped; nullopt at the end of the text or
    // when it ends inside the timestep (then pending_ says where). Throws on what no more bytes
    // would make right. `textSize` bounds the atom count a timestep can claim (a compressed
    // text's size is not known before its end: the line count is checked as it is read).
    template <class Cursor>
    std::optional<Block> readBlock(Cursor& cur, std::uint64_t textSize) {
        std::vector<std::string_view> tok;
        Block b;
        bool haveTimestep = false, haveAtoms = false, haveBox = false;
        auto ended = [&](const std::string& what) {
            pending_ = DataError(name(), DataError::line(cur.lineNumber() + 1), "file ends where " + what + " was expected");
            return std::nullopt;
        };
        while (!cur.atEnd()) {
            const std::string_view raw = cur.next();
            const std::string_view line = text::trim(raw);
            if (line.empty()) continue;
            if (line.substr(0, 5) != "ITEM:") cur.fail("expected an \"ITEM:\" line, found \"" + std::string(line.substr(0, 40)) + "\"");
            const std::string_view item = text::trim(line.substr(5));
            if (item == "TIMESTEP") {
                if (cur.atEnd()) return ended("the timestep");
                if (!text::parseNumber(text::trim(cur.next()), b.timestep)) cur.fail("timestep is not an integer");
                haveTimestep = true;
            } else if (item == "TIME") {
                if (cur.atEnd()) return ended("the time");
                double t = 0;
                if (!text::parseNumber(text::trim(cur.next()), t) || !std::isfinite(t)) cur.fail("time is not a finite number");
                b.time = t;
            } else if (item == "NUMBER OF ATOMS") {
                if (cur.atEnd()) return ended("the number of atoms");
                if (!text::parseNumber(text::trim(cur.next()), b.atoms)) cur.fail("number of atoms is not a non-negative integer");
                haveAtoms = true;
            } else if (item.substr(0, 10) == "BOX BOUNDS") {
                b.box = BoxBounds{};
                b.box.triclinic = item.find("xy") != std::string_view::npos;
                double bound[3][3] = {};
                for (int k = 0; k < 3; ++k) {
                    if (cur.atEnd()) return ended("a box bounds line");
                    const std::size_t n = text::split(cur.next(), tok);
                    if (n != (b.box.triclinic ? 3u : 2u)) cur.fail(b.box.triclinic ? "a triclinic box line needs 3 numbers" : "a box line needs 2 numbers");
                    for (std::size_t c = 0; c < n; ++c)
                        if (!text::parseNumber(tok[c], bound[k][c]) || !std::isfinite(bound[k][c])) cur.fail("box bounds are not finite numbers");
                }
                double lo[3] = {bound[0][0], bound[1][0], bound[2][0]}, hi[3] = {bound[0][1], bound[1][1], bound[2][1]};
                if (b.box.triclinic) {
                    // The file holds the bounding box of the tilted cell; undo that (LAMMPS
                    // manual, "Triclinic (non-orthogonal) simulation boxes").
                    const double xy = bound[0][2], xz = bound[1][2], yz = bound[2][2];
                    b.box.xy = xy, b.box.xz = xz, b.box.yz = yz;
                    lo[0] -= std::min({0.0, xy, xz, xy + xz});
                    hi[0] -= std::max({0.0, xy, xz, xy + xz});
                    lo[1] -= std::min(0.0, yz);
                    hi[1] -= std::max(0.0, yz);
                }
                b.box.lo = glm::dvec3(lo[0], lo[1], lo[2]);
                b.box.hi = glm::dvec3(hi[0], hi[1], hi[2]);
                haveBox = true;
            } else if (item.substr(0, 5) == "ATOMS") {
                if (!haveTimestep || !haveAtoms) cur.fail("ITEM: ATOMS before ITEM: TIMESTEP and ITEM: NUMBER OF ATOMS");
                if (!haveBox) cur.fail("ITEM: ATOMS before ITEM: BOX BOUNDS");
                b.columns.clear();
                text::split(item.substr(5), tok);
                for (std::string_view t : tok) b.columns.emplace_back(t);
                if (b.columns.empty()) cur.fail("ITEM: ATOMS names no columns");
                // Each atom line needs at least two bytes a column ("1 1 0 0 0\n", the last
                // newline optional): a count the rest of the file cannot hold is not there yet
                // (or a lie), caught before anything is allocated.
                const std::uint64_t remaining = textSize - cur.offset();
                if (b.atoms > (remaining / 2 + remaining % 2) / b.columns.size()) {  // (remaining + 1) / 2 without overflow
                    pending_ = DataError(name(), DataError::line(cur.lineNumber()),
                                         "NUMBER OF ATOMS is " + std::to_string(b.atoms) + " but the rest of the file (" + std::to_string(remaining) +
                                             " bytes) cannot hold that many lines of " + std::to_string(b.columns.size()) + " columns");
                    return std::nullopt;
                }
                b.dataOffset = cur.offset();
                b.dataLine = cur.lineNumber() + 1;
                if (!cur.skip(b.atoms)) {
                    pending_ = DataError(name(), DataError::line(cur.lineNumber()), "file ends inside the atoms of timestep " + std::to_string(b.timestep) +
                                                                                         " (expected " + std::to_string(b.atoms) + " atom lines)");
                    return std::nullopt;
                }
                b.dataEnd = cur.offset();
                return b;
            } else {
                // ITEM: UNITS and others carry one value line we do not need.
                if (cur.atEnd()) return ended("the value of ITEM: " + std::string(item));
                cur.next();
            }
        }
        if (haveTimestep || haveAtoms || haveBox) return ended("ITEM: ATOMS");
        return std::nullopt;
    }

    MappedFile file_;
    std::unique_ptr<CompressedText> z_;  // a gzip or zstd dump: file_ holds the compressed bytes
    std::vector<Block> blocks_;
    float defaultRadius_ = 0.5f;
    std::size_t indexedEnd_ = 0;        // the end of the last complete timestep
    std::uint64_t indexedLine_ = 1;     // the line after it
    std::uint64_t fingerprint_ = 0;     // hash of the (up to) kFingerprintBytes before indexedEnd_
    std::optional<DataError> pending_;  // why the text after indexedEnd_ is no timestep yet
    std::optional<DataError> broken_;   // the file lost what was indexed: every load fails
};

} // namespace

std::unique_ptr<ParticleSource> open(const std::string& path) { return std::make_unique<LammpsSource>(path); }

} // namespace glyphcast::data::lammps