#include "renderer/data/Mmpld.h"

#include "renderer/data/MappedFile.h"
#include "renderer/data/TextScan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace glyphcast::data::mmpld {
namespace {

constexpr std::size_t kHeaderSize = 6 + 2 + 4 + 24 + 24;
constexpr std::uint32_t kMaxLists = 256;  // one type per list; ParticleSet holds 256 types

template <class T>
T readAt(const char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);  // the format is little-endian, as is every host we target
    return v;
}

// Bounds-checked reader over one frame of the mapped file.
struct Reader {
    const char* base;      // start of the file
    std::size_t pos, end;  // absolute offsets
    bool take(std::size_t n) {
        if (end - pos < n) return false;
        pos += n;
        return true;
    }
    template <class T>
    bool read(T& v) {
        if (end - pos < sizeof(T)) return false;
        v = readAt<T>(base + pos);
        pos += sizeof(T);
        return true;
    }
};

struct ListLayout {
    VertexType vertexType;
    ColourType colourType;
    float globalRadius;
    glm::u8vec4 globalColour;
    float intensityMin, intensityMax;
    std::uint64_t count;
    std::size_t dataOffset;
    std::size_t stride;
};

// How a frame may be laid out; files do not say which of these they use, the seek table does.
struct Variant {
    bool timestamp;
    bool clusterInfo;
};

// Parses the list headers of the frame in [begin, end) under one variant. Returns an empty
// string on success, else why this reading fails. Reads no particle data, allocates at most
// kMaxLists entries.
std::string layoutFrame(const char* base, std::size_t begin, std::size_t end, std::uint16_t version,
                        Variant variant, std::vector<ListLayout>& lists) {
    lists.clear();
    Reader r{base, begin, end};
    float timestamp = 0;
    if (variant.timestamp && !r.read(timestamp)) return "frame header is truncated";
    std::uint32_t listCount = 0;
    if (!r.read(listCount)) return "frame header is truncated";
    if (listCount > kMaxLists) return "frame claims " + std::to_string(listCount) + " particle lists (at most 256 supported)";
    for (std::uint32_t i = 0; i < listCount; ++i) {
        ListLayout l{};
        std::uint8_t vt = 0, ct = 0;
        const std::size_t at = r.pos;
        if (!r.read(vt) || !r.read(ct)) return "list header truncated at byte " + std::to_string(at);
        if (!validVertexType(vt) || vt == 0)
            return "list " + std::to_string(i) + " has unknown vertex type " + std::to_string(vt) + " at byte " + std::to_string(at);
        if (!validColourType(ct))
            return "list " + std::to_string(i) + " has unknown colour type " + std::to_string(ct) + " at byte " + std::to_string(at + 1);
        l.vertexType = static_cast<VertexType>(vt);
        l.colourType = static_cast<ColourType>(ct);
        l.globalRadius = -1.0f;
        if (l.vertexType != VertexType::FloatXyzr && !r.read(l.globalRadius)) return "list header truncated";
        l.intensityMin = 0.0f;
        l.intensityMax = 1.0f;
        l.globalColour = {255, 255, 255, 255};
        if (l.colourType == ColourType::None) {
            if (!r.read(l.globalColour)) return "list header truncated";
        } else if (l.colourType == ColourType::FloatI || l.colourType == ColourType::DoubleI) {
            // 1.3 stores float ranges even for double intensities (a known quirk of the spec).
            if (!r.read(l.intensityMin) || !r.read(l.intensityMax)) return "list header truncated";
        }
        if (!r.read(l.count)) return "list header truncated";
        if (version >= 103 && !r.take(24)) return "list header truncated";
        l.stride = vertexSize(l.vertexType) + colourSize(l.colourType);
        l.dataOffset = r.pos;
        const std::size_t available = r.end - r.pos;
        if (l.stride > 0 && l.count > available / l.stride)
            return "list " + std::to_string(i) + " claims " + std::to_string(l.count) + " particles but only " +
                   std::to_string(available / l.stride) + " fit in the frame";
        r.pos += static_cast<std::size_t>(l.count) * l.stride;
        if (variant.clusterInfo) {
            std::uint32_t clusters = 0;
            std::uint64_t bytes = 0;
            if (!r.read(clusters) || !r.read(bytes) || bytes > r.end - r.pos) return "cluster info truncated";
            r.pos += static_cast<std::size_t>(bytes);
        }
        lists.push_back(l);
    }
    if (r.pos != end)
        return "frame data is " + std::to_string(r.pos - begin) + " bytes but the seek table gives " + std::to_string(end - begin);
    return {};
}

class MmpldSource final : public ParticleSource {
public:
    explicit MmpldSource(const std::string& path) : file_(path) {
        const char* d = file_.data();
        const std::size_t size = file_.size();
        if (size < kHeaderSize) fail(0, "file is " + std::to_string(size) + " bytes, shorter than the 60-byte MMPLD header");
        if (std::memcmp(d, "MMPLD\0", 6) != 0) fail(0, "not an MMPLD file (bad magic)");
        version_ = readAt<std::uint16_t>(d + 6);
        if (version_ < 100 || version_ > 103)
            fail(6, "unsupported MMPLD version " + std::to_string(version_ / 100) + "." + std::to_string(version_ % 100) +
                        " (1.0 to 1.3 are supported)");
        const std::uint32_t frames = readAt<std::uint32_t>(d + 8);
        if (frames == 0) fail(8, "file has no frames");
        // The seek table must fit in the file; this bounds what we allocate for it.
        if (frames > (size - kHeaderSize) / 8)
            fail(8, "header claims " + std::to_string(frames) + " frames but the file cannot hold their seek table");
        const std::size_t tableEntries = std::min<std::size_t>(frames + 1u, (size - kHeaderSize) / 8);
        std::vector<std::uint64_t> table(tableEntries);
        for (std::size_t i = 0; i < tableEntries; ++i) table[i] = readAt<std::uint64_t>(d + kHeaderSize + 8 * i);
        // MegaMol writes frames + 1 offsets (the last is the end of the file); some writers only
        // `frames`. The first frame starts right after the table, which tells the two apart.
        std::size_t entries = frames;
        if (tableEntries == frames + 1u && table[0] == kHeaderSize + 8ull * (frames + 1u)) entries = frames + 1u;
        else if (table[0] != kHeaderSize + 8ull * frames)
            fail(kHeaderSize, "seek table does not start at the first frame (offset " + std::to_string(table[0]) + ")");
        table.resize(entries);
        if (entries == frames) table.push_back(size);
        for (std::size_t i = 0; i + 1 < table.size(); ++i)
            if (table[i] > table[i + 1] || table[i + 1] > size)
                fail(kHeaderSize + 8 * (i + 1), "seek table entry " + std::to_string(i + 1) + " (" + std::to_string(table[i + 1]) +
                                                     ") is out of order or past the end of the file (" + std::to_string(size) + " bytes)");
        offsets_ = std::move(table);
    }

    std::string name() const override { return file_.path(); }
    std::string format() const override { return "mmpld"; }
    std::size_t frameCount() const override { return offsets_.size() - 1; }
    std::vector<std::string> attributeNames() const override { return {"intensity"}; }

    ParticleSet loadFrame(std::size_t frame, const LoadOptions& options) override {
        if (frame >= frameCount())
            throw DataError(name(), "", "frame " + std::to_string(frame) + " does not exist (the file has " + std::to_string(frameCount()) + ")");
        file_.requireIntact();
        const std::size_t begin = offsets_[frame], end = offsets_[frame + 1];
        std::vector<ListLayout> lists;
        const std::vector<Variant> variants = version_ >= 102
            ? std::vector<Variant>{{true, false}, {false, false}}
            : version_ == 101 ? std::vector<Variant>{{false, false}, {false, true}} : std::vector<Variant>{{false, false}};
        std::string firstError;
        bool matched = false;
        for (const Variant& v : variants) {
            const std::string why = layoutFrame(file_.data(), begin, end, version_, v, lists);
            if (why.empty()) {
                matched = true;
                break;
            }
            if (firstError.empty()) firstError = why;
        }
        if (!matched) fail(begin, "frame " + std::to_string(frame) + ": " + firstError);
        return decode(lists, options);
    }

private:
    [[noreturn]] void fail(std::size_t offset, const std::string& reason) const {
        throw DataError(file_.path(), DataError::byte(offset), reason);
    }

    ParticleSet decode(const std::vector<ListLayout>& lists, const LoadOptions& options) const {
        std::uint64_t total = 0;
        bool anyRadius = false, anyColour = false, anyIntensity = false;
        for (const ListLayout& l : lists) {
            total += l.count;
            anyRadius |= l.vertexType == VertexType::FloatXyzr;
            anyIntensity |= l.colourType == ColourType::FloatI || l.colourType == ColourType::DoubleI;
            anyColour |= l.colourType != ColourType::None && l.colourType != ColourType::FloatI && l.colourType != ColourType::DoubleI;
        }
        const bool keepRadius = anyRadius && options.perParticleRadius && !options.radius;
        const bool keepColour = anyColour && options.perParticleColour;
        const bool keepIntensity = anyIntensity && options.colourBy == "intensity";
        if (!options.colourBy.empty() && options.colourBy != "intensity")
            throw DataError(name(), "", "cannot colour by \"" + options.colourBy + "\": MMPLD files only have \"intensity\"");
        if (!options.colourBy.empty() && !anyIntensity)
            throw DataError(name(), "", "cannot colour by intensity: no list of this frame has intensities");

        // One rank's share: particles [shareFirst, shareEnd) of the frame, over its lists.
        std::uint64_t shareFirst = 0, shareEnd = total;
        ShareFacts facts;
        if (options.share) {
            const std::uint64_t n = std::max(options.share->count, 1u), k = std::min<std::uint64_t>(options.share->index, n);
            shareFirst = total / n * k + total % n * k / n;
            shareEnd = k + 1 >= n ? total : total / n * (k + 1) + total % n * (k + 1) / n;
            facts.rows = shareEnd - shareFirst;
            facts.radiusSum.assign(lists.size(), 0.0);
            facts.radiusRows.assign(lists.size(), 0);
        }
        const std::uint64_t rows = shareEnd - shareFirst;
        ParticleSet set;
        set.types.clear();
        set.positions.reserve(rows);
        if (lists.size() > 1) set.typeIds.reserve(rows);
        if (keepRadius) set.radii.reserve(rows);
        if (keepColour) set.colours.reserve(rows);
        if (keepIntensity) set.attribute = ParticleAttribute::accumulating("intensity", rows);
        if (options.keepKeys) set.keys.reserve(rows);
        text::ProgressTicker ticker(options.progress, file_.size(), options.progressThresholdBytes);
        std::uint64_t placeBase = 0;

        for (std::size_t li = 0; li < lists.size(); ++li) {
            const ListLayout& l = lists[li];
            ParticleType type;
            type.name = "list" + std::to_string(li);
            type.radius = l.globalRadius > 0 ? l.globalRadius : 0.0f;
            type.colour = l.colourType == ColourType::None ? l.globalColour : categoricalColour(li);
            double radiusSum = 0;
            // This list's rows within the share (all of them when the frame is read whole).
            const std::uint64_t from = std::clamp(shareFirst, placeBase, placeBase + l.count) - placeBase;
            const std::uint64_t to = std::clamp(shareEnd, placeBase, placeBase + l.count) - placeBase;
            const char* p = file_.data() + l.dataOffset + from * l.stride;
            for (std::uint64_t i = from; i < to; ++i, p += l.stride) {
                glm::vec3 pos;
                float radius = type.radius;
                switch (l.vertexType) {
                case VertexType::FloatXyz: pos = readAt<glm::vec3>(p); break;
                case VertexType::FloatXyzr: {
                    const glm::vec4 v = readAt<glm::vec4>(p);
                    pos = glm::vec3(v);
                    radius = v.w;
                    break;
                }
                case VertexType::ShortXyz: {
                    const glm::u16vec3 v = readAt<glm::u16vec3>(p);
                    pos = glm::vec3(v);
                    break;
                }
                case VertexType::DoubleXyz: {
                    const glm::dvec3 d = readAt<glm::dvec3>(p);
                    pos = fitsFloat(d) ? glm::vec3(d) : glm::vec3(std::numeric_limits<float>::quiet_NaN());  // skipped below
                    break;
                }
                case VertexType::None: break;
                }
                const std::uint64_t place = placeBase + i - shareFirst;  // in the frame (or share), over its lists, skipped ones counted
                if (!std::isfinite(pos.x) || !std::isfinite(pos.y) || !std::isfinite(pos.z) || !std::isfinite(radius) || radius < 0) {
                    ++set.skippedNonFinite;
                    continue;
                }
                set.positions.push_back(pos);
                if (options.keepKeys) set.keys.push_back(static_cast<std::uint32_t>(place));
                if (lists.size() > 1) set.typeIds.push_back(static_cast<std::uint8_t>(li));
                radiusSum += radius;
                if (keepRadius) set.radii.push_back(radius);
                const char* c = p + vertexSize(l.vertexType);
                if (keepColour) set.colours.push_back(readColour(l, c, type.colour));
                if (keepIntensity) {
                    float v = l.colourType == ColourType::FloatI ? readAt<float>(c)
                              : l.colourType == ColourType::DoubleI ? static_cast<float>(readAt<double>(c))
                                                                     : std::numeric_limits<float>::quiet_NaN();
                    set.attribute->append(v);
                }
                if ((i & 0xfffff) == 0) ticker.update(static_cast<std::uint64_t>(p - file_.data()));
            }
            // Lists with per-particle radii get their mean as the type radius, used when the
            // scene drops per-particle radii.
            if (l.vertexType == VertexType::FloatXyzr && l.count > 0) {
                if (options.share) {
                    facts.radiusSum[li] = radiusSum;
                    facts.radiusRows[li] = to - from;
                } else {
                    type.radius = static_cast<float>(radiusSum / static_cast<double>(l.count));
                }
            }
            placeBase += l.count;
            if (options.radius && !options.share) type.radius = *options.radius;
            set.types.push_back(type);
        }
        if (set.types.empty()) set.types.push_back(ParticleType{});
        if (set.attribute && !options.share) set.attribute->finishRange();
        // Prefer the range the lists declare, when they do.
        if (set.attribute) {
            bool declared = false;
            float lo = 0, hi = 0;
            for (const ListLayout& l : lists) {
                if (l.colourType != ColourType::FloatI && l.colourType != ColourType::DoubleI) continue;
                if (!(l.intensityMax > l.intensityMin)) continue;
                lo = declared ? std::min(lo, l.intensityMin) : l.intensityMin;
                hi = declared ? std::max(hi, l.intensityMax) : l.intensityMax;
                declared = true;
            }
            if (declared) {
                set.attribute->min = lo;
                set.attribute->max = hi;
            }
        }
        ticker.finish();
        if (options.share) {
            set.share = std::move(facts);  // the types' compaction waits for every share's
            set.checkInvariants();
            return set;
        }
        set.compactTypes();
        set.checkInvariants();
        return set;
    }

    static glm::u8vec4 readColour(const ListLayout& l, const char* c, glm::u8vec4 fallback) {
        auto toByte = [](float f) { return static_cast<std::uint8_t>(std::lround(std::clamp(std::isfinite(f) ? f : 0.0f, 0.0f, 1.0f) * 255.0f)); };
        switch (l.colourType) {
        case ColourType::Rgb8: return {static_cast<std::uint8_t>(c[0]), static_cast<std::uint8_t>(c[1]), static_cast<std::uint8_t>(c[2]), 255};
        case ColourType::Rgba8: return readAt<glm::u8vec4>(c);
        case ColourType::FloatRgb: {
            const glm::vec3 v = readAt<glm::vec3>(c);
            return {toByte(v.r), toByte(v.g), toByte(v.b), 255};
        }
        case ColourType::FloatRgba: {
            const glm::vec4 v = readAt<glm::vec4>(c);
            return {toByte(v.r), toByte(v.g), toByte(v.b), toByte(v.a)};
        }
        case ColourType::UShortRgba: {
            const glm::u16vec4 v = readAt<glm::u16vec4>(c);
            return {static_cast<std::uint8_t>(v.r >> 8), static_cast<std::uint8_t>(v.g >> 8), static_cast<std::uint8_t>(v.b >> 8),
                    static_cast<std::uint8_t>(v.a >> 8)};
        }
        default: return fallback;
        }
    }

    MappedFile file_;
    std::uint16_t version_ = 0;
    std::vector<std::uint64_t> offsets_;  // frameCount + 1 entries
};

template <class T>
void append(std::vector<std::uint8_t>& out, const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof v);
}

} // namespace

std::size_t vertexSize(VertexType t) {
    switch (t) {
    case VertexType::None: return 0;
    case VertexType::FloatXyz: return 12;
    case VertexType::FloatXyzr: return 16;
    case VertexType::ShortXyz: return 6;
    case VertexType::DoubleXyz: return 24;
    }
    return 0;
}

std::size_t colourSize(ColourType t) {
    switch (t) {
    case ColourType::None: return 0;
    case ColourType::Rgb8: return 3;
    case ColourType::Rgba8: return 4;
    case ColourType::FloatI: return 4;
    case ColourType::FloatRgb: return 12;
    case ColourType::FloatRgba: return 16;
    case ColourType::UShortRgba: return 8;
    case ColourType::DoubleI: return 8;
    }
    return 0;
}

bool validVertexType(std::uint8_t t) { return t <= 4; }
bool validColourType(std::uint8_t t) { return t <= 7; }

void write(const std::string& path, const std::vector<Frame>& frames, const WriteOptions& options) {
    std::vector<std::uint8_t> header;
    header.insert(header.end(), {'M', 'M', 'P', 'L', 'D', 0});
    append(header, options.version);
    append(header, static_cast<std::uint32_t>(frames.size()));
    protocol::Box3 box;
    for (const Frame& f : frames)
        for (const List& l : f.lists) {
            box.extend(glm::dvec3(l.bounds[0], l.bounds[1], l.bounds[2]));
            box.extend(glm::dvec3(l.bounds[3], l.bounds[4], l.bounds[5]));
        }
    if (box.empty()) box = protocol::Box3{glm::dvec3(0), glm::dvec3(0)};
    for (int twice = 0; twice < 2; ++twice) {
        append(header, glm::vec3(box.lo));
        append(header, glm::vec3(box.hi));
    }
    std::vector<std::vector<std::uint8_t>> bodies;
    for (const Frame& f : frames) {
        std::vector<std::uint8_t> b;
        if (options.version >= 102 && options.timestamps) append(b, f.timestamp);
        append(b, static_cast<std::uint32_t>(f.lists.size()));
        for (const List& l : f.lists) {
            append(b, static_cast<std::uint8_t>(l.vertexType));
            append(b, static_cast<std::uint8_t>(l.colourType));
            if (l.vertexType != VertexType::FloatXyzr) append(b, l.globalRadius);
            if (l.colourType == ColourType::None) append(b, l.globalColour);
            else if (l.colourType == ColourType::FloatI || l.colourType == ColourType::DoubleI) {
                append(b, l.intensityMin);
                append(b, l.intensityMax);
            }
            append(b, l.count);
            if (options.version >= 103) b.insert(b.end(), reinterpret_cast<const std::uint8_t*>(l.bounds), reinterpret_cast<const std::uint8_t*>(l.bounds) + 24);
            b.insert(b.end(), l.data.begin(), l.data.end());
        }
        bodies.push_back(std::move(b));
    }
    const std::size_t entries = frames.size() + (options.endOffsetInSeekTable ? 1 : 0);
    std::uint64_t offset = header.size() + 8 * entries;
    for (std::size_t i = 0; i < entries; ++i) {
        append(header, offset);
        if (i < bodies.size()) offset += bodies[i].size();
    }
    std::FILE* out = std::fopen(path.c_str(), "wb");
    if (!out) throw DataError(path, "", "cannot open for writing");
    bool ok = std::fwrite(header.data(), 1, header.size(), out) == header.size();
    for (const auto& b : bodies) ok = ok && std::fwrite(b.data(), 1, b.size(), out) == b.size();
    ok = (std::fclose(out) == 0) && ok;
    if (!ok) throw DataError(path, "", "write failed");
}

Frame frameFromParticles(const ParticleSet& set) {
    Frame frame;
    frame.lists.resize(set.types.size());
    for (std::size_t t = 0; t < set.types.size(); ++t) {
        List& l = frame.lists[t];
        l.vertexType = set.radii.empty() ? VertexType::FloatXyz : VertexType::FloatXyzr;
        l.colourType = set.attribute ? ColourType::FloatI : set.colours.empty() ? ColourType::None : ColourType::Rgba8;
        l.globalRadius = set.types[t].radius;
        l.globalColour = set.types[t].colour;
        if (set.attribute) {
            l.intensityMin = set.attribute->min;
            l.intensityMax = set.attribute->max;
        }
    }
    std::vector<protocol::Box3> boxes(set.types.size());
    set.forEachPosition([&](std::size_t i, const glm::vec3& p) {
        List& l = frame.lists[set.typeOf(i)];
        ++l.count;
        boxes[set.typeOf(i)].extend(glm::dvec3(p));
        if (set.radii.empty()) append(l.data, p);
        else append(l.data, glm::vec4(p, set.radii[i]));
        if (set.attribute) append(l.data, set.attribute->values[i]);
        else if (!set.colours.empty()) append(l.data, set.colours[i]);
    });
    for (std::size_t t = 0; t < boxes.size(); ++t) {
        const protocol::Box3 b = boxes[t].empty() ? protocol::Box3{glm::dvec3(0), glm::dvec3(0)} : boxes[t];
        const float v[6] = {float(b.lo.x), float(b.lo.y), float(b.lo.z), float(b.hi.x), float(b.hi.y), float(b.hi.z)};
        std::copy(v, v + 6, frame.lists[t].bounds);
    }
    return frame;
}

std::unique_ptr<ParticleSource> open(const std::string& path) { return std::make_unique<MmpldSource>(path); }

} // namespace glyphcast::data::mmpld