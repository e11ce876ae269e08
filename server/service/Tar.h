#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

struct archive;

namespace glyphcast::service {

// A POSIX ustar archive of regular files, written by libarchive piece by piece as the reader
// asks, so that a large one streams from disk without being held in memory (at most one
// 64 KiB chunk of a file is). Its size is known before the first byte (for Content-Length):
// a 512-byte header and the data padded to 512 bytes an entry, and two zero blocks at the end.
class TarStream {
public:
    struct Entry {
        std::string name;             // inside the archive, 1..100 bytes
        std::filesystem::path path;   // on disk
        std::uint64_t size = 0;       // bytes, under 8 GiB; the file must not change while it streams
    };

    // Throws std::invalid_argument for a name or size that does not fit a ustar header.
    explicit TarStream(std::vector<Entry> entries, std::int64_t mtime = 0);
    ~TarStream();
    TarStream(const TarStream&) = delete;
    TarStream& operator=(const TarStream&) = delete;

    std::uint64_t size() const { return size_; }
    bool done() const { return offset_ == size_; }
    // Fills up to `capacity` bytes; returns how many (0 only when done). Throws
    // std::runtime_error when a file cannot be read or is shorter than its entry says, or
    // when libarchive fails or writes other than the promised size.
    std::size_t read(char* out, std::size_t capacity);

private:
    static std::ptrdiff_t take(struct archive*, void* self, const void* data, std::size_t n);  // libarchive's write callback
    void step();  // has libarchive write the next piece: a header, a chunk of data, or the end
    [[noreturn]] void fail(const std::string& what) const;

    std::vector<Entry> entries_;
    std::int64_t mtime_;
    std::uint64_t size_ = 0, offset_ = 0;
    struct archive* archive_ = nullptr;
    std::vector<char> pending_;  // written by libarchive, not yet read
    std::size_t pendingAt_ = 0;
    std::size_t entry_ = 0;      // the entry being written; entries_.size(): all written
    bool headerWritten_ = false, closed_ = false;
    std::uint64_t entryDone_ = 0;
    std::ifstream file_;
    std::vector<char> chunk_;
};

} // namespace glyphcast::service
