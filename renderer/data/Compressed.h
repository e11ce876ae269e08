#pragma once

// Compressed text dumps (LAMMPS `dump custom/gz`, `custom/zstd`, `xyz/gz`, or a dump gzipped
// afterwards) read with random access to their timesteps.
//
// A text loader indexes the decompressed text once, front to back, through scan(); meanwhile
// the places where decompression can start again are kept:
//  - gzip: an inflate checkpoint (the deflate block boundary's bit offset and the 32 KiB of
//    output before it, as zlib's examples/zran.c does) every kSpan bytes of text and at every
//    member's start, so a timestep is inflated from at most kSpan before it, never from the
//    start of the file; a timestep spanning several checkpoints inflates on several threads.
//  - zstd: frame starts (LAMMPS writes the whole dump as one frame, so usually just the first).
//    Within a frame there is no way in but from its start; readers paused where a read ended
//    are kept, so playing forward (and following a growing dump) continues where the last
//    timestep ended instead.

#include "renderer/data/MappedFile.h"
#include "renderer/data/TextScan.h"

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::data {

enum class Compression { None, Gzip, Zstd };

// By magic bytes: gzip 1f 8b, zstd 28 b5 2f fd.
Compression compressionOf(std::string_view head);
const char* compressionName(Compression c);

// Up to `want` bytes of the text that the first bytes of a compressed file (`head`) begin with,
// for recognising its format by content; what cannot be decompressed is left out.
std::string decompressHead(std::string_view head, Compression c, std::size_t want);

class CompressedText {
public:
    static constexpr std::uint64_t kSpan = 4u << 20;  // gzip: text between checkpoints (32 KiB each)

    // `file` holds the compressed bytes and outlives this.
    CompressedText(const MappedFile& file, Compression compression);
    ~CompressedText();
    CompressedText(const CompressedText&) = delete;
    CompressedText& operator=(const CompressedText&) = delete;

    Compression compression() const { return compression_; }

    // One pass over the whole text, once, before any read. A stream cut short (a dump still
    // being written) ends where its complete data ends; corrupt data throws DataError.
    text::StreamCursor scan();

    // Following a file that grew: a scan of the text from `offset` (a line start the scan
    // reached; the cursor numbers the line there `line`) over what the file holds now, from the
    // gzip checkpoint before it, or for zstd a reader paused at or before it by a load (a viewer
    // following the latest timestep leaves one at its end), else the frame's start.
    // resumeFingerprint(offset) hashes the compressed bytes that way in stands on (gzip: the
    // checkpoint's last 4 KiB; zstd: the last 4 KiB the scan read; and the file's first), to
    // tell a rewritten file. Not beside loads (the caller's exclusive lock).
    text::StreamCursor resume(std::uint64_t offset, std::uint64_t line);
    std::uint64_t resumeFingerprint(std::uint64_t offset) const;

    // Bytes [begin, end) of the text into `out`, from the nearest way in, decompressed on up to
    // `threads` threads where checkpoints split the range. Thread-safe; throws DataError.
    void read(std::uint64_t begin, std::uint64_t end, std::string& out, unsigned threads = 1) const;

    // Ways in kept by the scan (checkpoints or frame starts).
    std::size_t entryPoints() const { return points_.size(); }

    struct Point {
        std::uint64_t in = 0, out = 0;   // compressed byte, text byte
        int bits = 0;                    // gzip: bits of the byte before `in` still to be read
        std::vector<unsigned char> window;  // gzip: the 32 KiB before `out`; empty at a member's start
    };
    struct Reader;  // a zstd reader paused where its last read ended

private:
    void readGzip(const Point& from, std::uint64_t begin, std::uint64_t end, char* out) const;
    void readZstd(std::uint64_t begin, std::uint64_t end, char* out) const;
    const Point& pointBefore(std::uint64_t offset) const;
    std::unique_ptr<Reader> takeReader(std::uint64_t offset) const;  // zstd: nearest paused before offset, or new

    const MappedFile& file_;
    Compression compression_;
    std::vector<Point> points_;  // by `out`, filled by the scan
    std::uint64_t scannedBytes_ = 0;  // the compressed file's size when last scanned
    mutable std::mutex readersMutex_;
    mutable std::vector<std::unique_ptr<Reader>> readers_;
};

} // namespace glyphcast::data
