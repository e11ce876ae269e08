#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace glyphcast::service {

// A POSIX ustar archive of regular files, produced piece by piece so that a large one streams
// from disk without being held in memory. The size is known up front (for Content-Length).
class TarStream {
public:
    struct Entry {
        std::string name;             // inside the archive, at most 100 bytes
        std::filesystem::path path;   // on disk
        std::uint64_t size = 0;       // bytes; the file must not change while it streams
    };

    // Throws std::invalid_argument for a name that does not fit a ustar header.
    explicit TarStream(std::vector<Entry> entries, std::int64_t mtime = 0);

    std::uint64_t size() const { return size_; }
    bool done() const { return offset_ == size_; }
    // Fills up to `capacity` bytes; returns how many (0 only when done). Throws
    // std::runtime_error when a file cannot be read or is shorter than its entry says.
    std::size_t read(char* out, std::size_t capacity);

    // One 512-byte header (exposed for tests).
    static std::array<char, 512> header(std::string_view name, std::uint64_t size, std::int64_t mtime);

private:
    std::vector<Entry> entries_;
    std::int64_t mtime_;
    std::uint64_t size_ = 0, offset_ = 0;
    // Where the stream is: entry index, and the part of it (header, data, padding).
    std::size_t entry_ = 0;
    std::uint64_t partOffset_ = 0;
    int part_ = 0;  // 0 header, 1 data, 2 padding; entry_ == entries_.size(): the two end blocks
    std::ifstream file_;
};

} // namespace glyphcast::service