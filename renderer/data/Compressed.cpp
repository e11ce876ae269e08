#include "renderer/data/Compressed.h"

#include "renderer/data/DataError.h"
#include "renderer/data/ParallelText.h"

#define ZLIB_CONST
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cstring>

namespace glyphcast::data {
namespace {

constexpr std::size_t kWindow = 32768;  // deflate's largest distance
constexpr std::size_t kMaxReaders = 4;  // zstd readers kept paused

bool isGzipMagic(const char* p, std::size_t n) { return n >= 2 && static_cast<unsigned char>(p[0]) == 0x1f && static_cast<unsigned char>(p[1]) == 0x8b; }

uInt clampInput(std::size_t n) { return static_cast<uInt>(std::min<std::size_t>(n, 1u << 30)); }

[[noreturn]] void corrupt(const MappedFile& file, const char* codec, std::uint64_t at, const std::string& why) {
    throw DataError(file.path(), "", std::string("corrupt ") + codec + " data near compressed byte " + std::to_string(at) + ": " + why);
}

[[noreturn]] void cutShort(const MappedFile& file) {
    throw DataError(file.path(), "", "the compressed data ends before the text its index found: the file was cut or changed since it was opened");
}

// zlib's z_stream, ended with its owner.
struct Inflater {
    z_stream s{};
    explicit Inflater(int windowBits) {
        if (inflateInit2(&s, windowBits) != Z_OK) throw std::bad_alloc();
    }
    ~Inflater() { inflateEnd(&s); }
    Inflater(const Inflater&) = delete;
    Inflater& operator=(const Inflater&) = delete;
};

// The gzip scan: inflates block by block, keeping the last 32 KiB of text in a ring to copy
// into each checkpoint. It starts at the file's start, or (following a growing file) at a
// checkpoint, handing out the text from `from` on.
class GzipScan {
public:
    GzipScan(const MappedFile& file, std::vector<CompressedText::Point>& points) : file_(file), points_(points), z_(47) {
        z_.s.next_in = reinterpret_cast<const Bytef*>(file.data());
        z_.s.avail_in = clampInput(file.size());
        points_.push_back({0, 0, 0, {}});
    }

    GzipScan(const MappedFile& file, std::vector<CompressedText::Point>& points, const CompressedText::Point& start, std::uint64_t from)
        : file_(file), points_(points), z_(start.window.empty() ? 47 : -15), raw_(!start.window.empty()) {
        std::size_t at = static_cast<std::size_t>(start.in);
        if (raw_) {
            if (start.bits) inflatePrime(&z_.s, start.bits, static_cast<unsigned char>(file.data()[at - 1]) >> (8 - start.bits));
            inflateSetDictionary(&z_.s, start.window.data(), static_cast<uInt>(start.window.size()));
            const std::size_t have = start.window.size();
            for (std::size_t i = 0; i < have; ++i) ring_[static_cast<std::size_t>((start.out - have + i) % kWindow)] = start.window[i];
        }
        z_.s.next_in = reinterpret_cast<const Bytef*>(file.data() + at);
        z_.s.avail_in = clampInput(file.size() - at);
        out_ = lastPoint_ = start.out;
        skip_ = from - start.out;
    }

    std::size_t fill(char* out, std::size_t capacity) {
        std::size_t produced = 0;
        while (produced == 0 && !ended_) {
            const std::size_t consumed = consumedBytes();
            if (z_.s.avail_in == 0) {
                if (consumed == file_.size()) {
                    ended_ = true;  // cut short (still being written): complete_ stays false
                    break;
                }
                z_.s.avail_in = clampInput(file_.size() - consumed);
            }
            z_.s.next_out = reinterpret_cast<Bytef*>(out + produced);
            z_.s.avail_out = clampInput(capacity - produced);
            const uInt before = z_.s.avail_out;
            const int r = inflate(&z_.s, Z_BLOCK);
            std::size_t n = before - z_.s.avail_out;
            remember(out + produced, n);
            if (skip_ > 0) {  // text before `from`, handed out by an earlier scan
                const std::size_t drop = static_cast<std::size_t>(std::min<std::uint64_t>(n, skip_));
                std::memmove(out + produced, out + produced + drop, n - drop);
                n -= drop;
                skip_ -= drop;
            }
            produced += n;
            if (r == Z_STREAM_END) {
                nextMember();
            } else if (r == Z_BUF_ERROR && n == 0 && z_.s.avail_in > 0) {
                corrupt(file_, "gzip", consumedBytes(), "inflate made no progress");  // never loop on it
            } else if (r == Z_OK || r == Z_BUF_ERROR) {
                if ((z_.s.data_type & 128) && !(z_.s.data_type & 64) && out_ - lastPoint_ >= CompressedText::kSpan) addPoint();
            } else {
                corrupt(file_, "gzip", consumedBytes(), z_.s.msg ? z_.s.msg : "inflate failed");
            }
        }
        return produced;
    }

private:
    std::size_t consumedBytes() const { return static_cast<std::size_t>(reinterpret_cast<const char*>(z_.s.next_in) - file_.data()); }

    void remember(const char* text, std::size_t n) {
        if (n >= kWindow) {
            text += n - kWindow;
            out_ += n - kWindow;
            n = kWindow;
        }
        for (std::size_t i = 0; i < n;) {
            const std::size_t at = static_cast<std::size_t>(out_ % kWindow);
            const std::size_t piece = std::min(n - i, kWindow - at);
            std::memcpy(ring_.data() + at, text + i, piece);
            i += piece;
            out_ += piece;
        }
    }

    void addPoint() {
        CompressedText::Point p;
        p.in = consumedBytes();
        p.out = out_;
        p.bits = z_.s.data_type & 7;
        const std::size_t have = static_cast<std::size_t>(std::min<std::uint64_t>(out_, kWindow));
        p.window.resize(have);
        for (std::size_t i = 0; i < have; ++i) p.window[i] = ring_[static_cast<std::size_t>((out_ - have + i) % kWindow)];
        points_.push_back(std::move(p));
        lastPoint_ = out_;
    }

    // A gzip file may be several members one after the other (`cat a.gz b.gz`, a run appended
    // to); anything else after a member (padding) ends the text.
    void nextMember() {
        if (raw_) {  // begun at a checkpoint: zlib stops before the member's CRC and length
            if (z_.s.avail_in < 8) {
                ended_ = true;  // not written yet
                return;
            }
            z_.s.next_in += 8;
            z_.s.avail_in -= 8;
            raw_ = false;
            inflateReset2(&z_.s, 47);
        }
        const std::size_t at = consumedBytes();
        if (!isGzipMagic(file_.data() + at, file_.size() - at)) {
            ended_ = true;
            complete_ = true;
            return;
        }
        inflateReset(&z_.s);
        points_.push_back({at, out_, 0, {}});
        lastPoint_ = out_;
    }

    const MappedFile& file_;
    std::vector<CompressedText::Point>& points_;
    Inflater z_;
    std::array<unsigned char, kWindow> ring_{};
    bool raw_ = false;  // inflating a member's body from a checkpoint (no header, no trailer check)
    std::uint64_t out_ = 0, lastPoint_ = 0;
    std::uint64_t skip_ = 0;
    bool ended_ = false;
    bool complete_ = false;  // the last member ended with its trailer

public:
    bool complete() const { return complete_; }
};

struct ZstdStream {
    ZSTD_DStream* d = ZSTD_createDStream();
    ZSTD_inBuffer in{};
    ZstdStream() {
        if (!d) throw std::bad_alloc();
    }
    ~ZstdStream() { ZSTD_freeDStream(d); }
    ZstdStream(const ZstdStream&) = delete;
    ZstdStream& operator=(const ZstdStream&) = delete;
};

} // namespace

struct CompressedText::Reader {
    ZstdStream z;
    std::uint64_t out = 0;  // the text byte the next output is
};

namespace {

// The zstd scan, from the file's start or (following a growing file) from a reader paused at
// or before `from`, handing out the text from `from` on.
class ZstdScan {
public:
    ZstdScan(const MappedFile& file, std::vector<CompressedText::Point>& points) : file_(file), points_(points), r_(std::make_unique<CompressedText::Reader>()) {
        r_->z.in = {file.data(), file.size(), 0};
        points_.push_back({0, 0, 0, {}});
    }
    ZstdScan(const MappedFile& file, std::vector<CompressedText::Point>& points, std::unique_ptr<CompressedText::Reader> reader, std::uint64_t from)
        : file_(file), points_(points), r_(std::move(reader)) {
        r_->z.in.src = file.data();  // the map may have moved since it paused
        r_->z.in.size = file.size();
        skip_ = from - r_->out;
    }

    std::size_t fill(char* out, std::size_t capacity) {
        if (ended_) return 0;
        ZSTD_outBuffer o{out, capacity, 0};
        while (o.pos == 0) {
            ZSTD_inBuffer& in = r_->z.in;
            const std::size_t before = in.pos;
            const std::size_t r = ZSTD_decompressStream(r_->z.d, &o, &in);
            if (ZSTD_isError(r)) corrupt(file_, "zstd", in.pos, ZSTD_getErrorName(r));
            if (r == 0 && in.pos < in.size) points_.push_back({in.pos, r_->out + o.pos, 0, {}});  // the next frame's start
            if (o.pos == 0 && in.pos == before) {  // no input left, nothing buffered: the end (or cut short)
                ended_ = true;
                break;
            }
            frameDone_ = r == 0;
            r_->out += o.pos;
            if (skip_ > 0) {  // text before `from`, handed out by an earlier scan
                const std::size_t drop = static_cast<std::size_t>(std::min<std::uint64_t>(o.pos, skip_));
                std::memmove(out, out + drop, o.pos - drop);
                o.pos -= drop;
                skip_ -= drop;
            }
        }
        return o.pos;
    }

    bool complete() const { return frameDone_; }

private:
    const MappedFile& file_;
    std::vector<CompressedText::Point>& points_;
    std::unique_ptr<CompressedText::Reader> r_;
    std::uint64_t skip_ = 0;
    bool ended_ = false;
    bool frameDone_ = true;  // the last call finished a frame: ending here is ending cleanly
};

} // namespace

Compression compressionOf(std::string_view head) {
    if (isGzipMagic(head.data(), head.size())) return Compression::Gzip;
    if (head.size() >= 4 && std::memcmp(head.data(), "\x28\xb5\x2f\xfd", 4) == 0) return Compression::Zstd;
    return Compression::None;
}

const char* compressionName(Compression c) {
    switch (c) {
    case Compression::Gzip: return "gzip";
    case Compression::Zstd: return "zstd";
    case Compression::None: break;
    }
    return "none";
}

std::string decompressHead(std::string_view head, Compression c, std::size_t want) {
    std::string out(want, '\0');
    std::size_t got = 0;
    if (c == Compression::Gzip) {
        Inflater z(47);
        z.s.next_in = reinterpret_cast<const Bytef*>(head.data());
        z.s.avail_in = clampInput(head.size());
        z.s.next_out = reinterpret_cast<Bytef*>(out.data());
        z.s.avail_out = clampInput(want);
        inflate(&z.s, Z_SYNC_FLUSH);
        got = want - z.s.avail_out;
    } else if (c == Compression::Zstd) {
        ZstdStream z;
        z.in = {head.data(), head.size(), 0};
        ZSTD_outBuffer o{out.data(), want, 0};
        while (o.pos < want) {
            const std::size_t before = z.in.pos, had = o.pos;
            if (ZSTD_isError(ZSTD_decompressStream(z.d, &o, &z.in)) || (z.in.pos == before && o.pos == had)) break;
        }
        got = o.pos;
    }
    out.resize(got);
    return out;
}

CompressedText::CompressedText(const MappedFile& file, Compression compression) : file_(file), compression_(compression) {}
CompressedText::~CompressedText() = default;

text::StreamCursor CompressedText::resume(std::uint64_t offset, std::uint64_t line) {
    // From the last way in at or before `offset` (gzip: a checkpoint; zstd: a reader paused
    // there by a load, else the frame's start); the ways in after it are found again.
    auto it = std::upper_bound(points_.begin(), points_.end(), offset, [](std::uint64_t o, const Point& p) { return o < p.out; });
    points_.erase(it, points_.end());
    scannedBytes_ = file_.size();
    if (compression_ == Compression::Zstd) {
        auto s = std::make_shared<ZstdScan>(file_, points_, takeReader(offset), offset);
        return text::StreamCursor([s](char* out, std::size_t n) { return s->fill(out, n); }, file_.path(), [s] { return s->complete(); }, offset, line);
    }
    const Point start = points_.back();
    auto s = std::make_shared<GzipScan>(file_, points_, start, offset);
    return text::StreamCursor([s](char* out, std::size_t n) { return s->fill(out, n); }, file_.path(), [s] { return s->complete(); }, offset, line);
}

std::uint64_t CompressedText::resumeFingerprint(std::uint64_t offset) const {
    // gzip: the bytes the checkpoint to resume from stands on; zstd (no checkpoints): the last
    // bytes the scan read. With the file's first bytes either way.
    const std::size_t in = compression_ == Compression::Gzip ? static_cast<std::size_t>(pointBefore(offset).in) : static_cast<std::size_t>(scannedBytes_);
    const std::size_t back = std::min<std::size_t>(in, 4096);
    return file_.hash(in - back, back) ^ (file_.hash(0, std::min<std::size_t>(in, 4096)) * 0x9e3779b97f4a7c15ull);
}

text::StreamCursor CompressedText::scan() {
    points_.clear();
    scannedBytes_ = file_.size();
    if (compression_ == Compression::Gzip) {
        auto s = std::make_shared<GzipScan>(file_, points_);
        return text::StreamCursor([s](char* out, std::size_t n) { return s->fill(out, n); }, file_.path(), [s] { return s->complete(); });
    }
    auto s = std::make_shared<ZstdScan>(file_, points_);
    return text::StreamCursor([s](char* out, std::size_t n) { return s->fill(out, n); }, file_.path(), [s] { return s->complete(); });
}

const CompressedText::Point& CompressedText::pointBefore(std::uint64_t offset) const {
    auto it = std::upper_bound(points_.begin(), points_.end(), offset, [](std::uint64_t o, const Point& p) { return o < p.out; });
    return *std::prev(it);  // points_[0] is at 0
}

void CompressedText::read(std::uint64_t begin, std::uint64_t end, std::string& out, unsigned threads) const {
    out.resize(static_cast<std::size_t>(end - begin));
    if (begin >= end) return;
    file_.requireIntact();
    if (compression_ == Compression::Zstd) {
        readZstd(begin, end, out.data());
        return;
    }
    // Cut [begin, end) at checkpoints into up to `threads` parts of about equal length.
    std::vector<std::uint64_t> cuts{begin};
    const std::uint64_t length = end - begin;
    for (unsigned k = 1; k < std::max(threads, 1u); ++k) {
        const std::uint64_t target = begin + length * k / threads;
        auto it = std::lower_bound(points_.begin(), points_.end(), target, [](const Point& p, std::uint64_t o) { return p.out < o; });
        if (it != points_.end() && it->out > cuts.back() && it->out < end) cuts.push_back(it->out);
    }
    cuts.push_back(end);
    text::runParts(static_cast<unsigned>(cuts.size() - 1), [&](unsigned k) {
        readGzip(pointBefore(cuts[k]), cuts[k], cuts[k + 1], out.data() + (cuts[k] - begin));
    });
}

void CompressedText::readGzip(const Point& from, std::uint64_t begin, std::uint64_t end, char* out) const {
    const bool raw = !from.window.empty();
    Inflater z(raw ? -15 : 47);
    std::size_t at = static_cast<std::size_t>(from.in);
    if (raw) {
        if (from.bits) {
            if (at == 0 || at > file_.size()) cutShort(file_);
            inflatePrime(&z.s, from.bits, static_cast<unsigned char>(file_.data()[at - 1]) >> (8 - from.bits));
        }
        inflateSetDictionary(&z.s, from.window.data(), static_cast<uInt>(from.window.size()));
    }
    if (at > file_.size()) cutShort(file_);
    z.s.next_in = reinterpret_cast<const Bytef*>(file_.data() + at);
    z.s.avail_in = clampInput(file_.size() - at);
    std::vector<char> discard(std::min<std::uint64_t>(begin - from.out, 1u << 20));
    std::uint64_t pos = from.out;
    bool inMemberBody = raw;  // raw inflate stops before a member's trailer
    while (pos < end) {
        if (z.s.avail_in == 0) {
            const std::size_t consumed = static_cast<std::size_t>(reinterpret_cast<const char*>(z.s.next_in) - file_.data());
            if (consumed >= file_.size()) cutShort(file_);
            z.s.avail_in = clampInput(file_.size() - consumed);
        }
        const bool skipping = pos < begin;
        z.s.next_out = reinterpret_cast<Bytef*>(skipping ? discard.data() : out + (pos - begin));
        z.s.avail_out = clampInput(skipping ? std::min<std::uint64_t>(discard.size(), begin - pos) : end - pos);
        const uInt before = z.s.avail_out;
        const int r = inflate(&z.s, Z_NO_FLUSH);
        pos += before - z.s.avail_out;
        if (r == Z_STREAM_END) {
            if (inMemberBody) {  // the member's CRC and length, read by zlib only in gzip mode
                if (z.s.avail_in < 8) cutShort(file_);
                z.s.next_in += 8;
                z.s.avail_in -= 8;
            }
            const std::size_t consumed = static_cast<std::size_t>(reinterpret_cast<const char*>(z.s.next_in) - file_.data());
            if (pos < end && !isGzipMagic(file_.data() + consumed, file_.size() - consumed)) cutShort(file_);
            inflateReset2(&z.s, 47);
            inMemberBody = false;
        } else if (r == Z_BUF_ERROR && z.s.avail_in == 0) {
            continue;  // more input, or the end of the file (cut short) at the top of the loop
        } else if (r != Z_OK) {
            corrupt(file_, "gzip", static_cast<std::uint64_t>(reinterpret_cast<const char*>(z.s.next_in) - file_.data()), z.s.msg ? z.s.msg : "inflate failed");
        }
    }
}

std::unique_ptr<CompressedText::Reader> CompressedText::takeReader(std::uint64_t offset) const {
    const Point& frame = pointBefore(offset);
    std::unique_ptr<Reader> reader;
    {
        // The paused reader nearest before `offset` in the same frame, if any.
        std::lock_guard lock(readersMutex_);
        auto best = readers_.end();
        for (auto it = readers_.begin(); it != readers_.end(); ++it)
            if ((*it)->out <= offset && (*it)->out >= frame.out && (best == readers_.end() || (*it)->out > (*best)->out)) best = it;
        if (best != readers_.end()) {
            reader = std::move(*best);
            readers_.erase(best);
        }
    }
    if (!reader) {
        reader = std::make_unique<Reader>();
        reader->z.in.pos = static_cast<std::size_t>(frame.in);
        reader->out = frame.out;
    }
    reader->z.in.src = file_.data();  // the map may have moved (grown) since it paused
    reader->z.in.size = file_.size();
    return reader;
}

void CompressedText::readZstd(std::uint64_t begin, std::uint64_t end, char* out) const {
    std::unique_ptr<Reader> reader = takeReader(begin);
    std::vector<char> discard(std::min<std::uint64_t>(begin - reader->out, 1u << 20));
    while (reader->out < end) {
        const bool skipping = reader->out < begin;
        ZSTD_outBuffer o{skipping ? discard.data() : out + (reader->out - begin),
                         static_cast<std::size_t>(skipping ? std::min<std::uint64_t>(discard.size(), begin - reader->out) : end - reader->out), 0};
        const std::size_t inBefore = reader->z.in.pos;
        const std::size_t r = ZSTD_decompressStream(reader->z.d, &o, &reader->z.in);
        if (ZSTD_isError(r)) corrupt(file_, "zstd", reader->z.in.pos, ZSTD_getErrorName(r));
        reader->out += o.pos;
        if (o.pos == 0 && reader->z.in.pos == inBefore) cutShort(file_);
    }
    std::lock_guard lock(readersMutex_);
    readers_.push_back(std::move(reader));
    if (readers_.size() > kMaxReaders)
        readers_.erase(std::min_element(readers_.begin(), readers_.end(), [](const auto& a, const auto& b) { return a->out < b->out; }));
}

} // namespace glyphcast::data
