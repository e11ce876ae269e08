#include "server/service/Tar.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace glyphcast::service {
namespace {

constexpr std::uint64_t kBlock = 512;

std::uint64_t padded(std::uint64_t n) { return (n + kBlock - 1) / kBlock * kBlock; }

void octal(char* field, std::size_t width, std::uint64_t value) {
    // width - 1 digits and a NUL, as GNU tar and libarchive write them.
    field[width - 1] = '\0';
    for (std::size_t i = width - 1; i-- > 0; value >>= 3) field[i] = static_cast<char>('0' + (value & 7u));
}

} // namespace

std::array<char, 512> TarStream::header(std::string_view name, std::uint64_t size, std::int64_t mtime) {
    if (name.empty() || name.size() > 100) throw std::invalid_argument("tar entry name must be 1..100 bytes: " + std::string(name));
    if (size >= (1ull << 33)) throw std::invalid_argument("tar entry over 8 GiB: " + std::string(name));
    std::array<char, 512> h{};
    std::memcpy(h.data(), name.data(), name.size());
    octal(h.data() + 100, 8, 0644);                                       // mode
    octal(h.data() + 108, 8, 0);                                          // uid
    octal(h.data() + 116, 8, 0);                                          // gid
    octal(h.data() + 124, 12, size);                                      // size
    octal(h.data() + 136, 12, static_cast<std::uint64_t>(std::max<std::int64_t>(mtime, 0)));
    h[156] = '0';                                                         // regular file
    std::memcpy(h.data() + 257, "ustar", 6);                              // magic with its NUL
    std::memcpy(h.data() + 263, "00", 2);                                 // version
    std::memcpy(h.data() + 265, "glyphcast", 9);                          // uname
    std::memcpy(h.data() + 297, "glyphcast", 9);                          // gname
    // The checksum is over the header with its own field as spaces.
    std::memset(h.data() + 148, ' ', 8);
    unsigned sum = 0;
    for (char c : h) sum += static_cast<unsigned char>(c);
    octal(h.data() + 148, 7, sum);  // six digits, NUL, then the space already there

    return h;
}

TarStream::TarStream(std::vector<Entry> entries, std::int64_t mtime) : entries_(std::move(entries)), mtime_(mtime) {
    for (const Entry& e : entries_) {
        header(e.name, e.size, mtime_);  // validates
        size_ += kBlock + padded(e.size);
    }
    size_ += 2 * kBlock;
}

std::size_t TarStream::read(char* out, std::size_t capacity) {
    std::size_t written = 0;
    while (written < capacity && offset_ < size_) {
        const std::size_t room = capacity - written;
        std::size_t n = 0;
        if (entry_ == entries_.size()) {  // the end: zero blocks
            n = static_cast<std::size_t>(std::min<std::uint64_t>(room, size_ - offset_));
            std::memset(out + written, 0, n);
        } else {
            const Entry& e = entries_[entry_];
            if (part_ == 0) {
                const std::array<char, 512> h = header(e.name, e.size, mtime_);
                n = static_cast<std::size_t>(std::min<std::uint64_t>(room, kBlock - partOffset_));
                std::memcpy(out + written, h.data() + partOffset_, n);
                if (partOffset_ + n == kBlock) {
                    part_ = 1;
                    partOffset_ = 0;
                    file_ = std::ifstream(e.path, std::ios::binary);
                    if (!file_) throw std::runtime_error("cannot read " + e.path.string());
                    offset_ += n;
                    written += n;
                    continue;
                }
            } else if (part_ == 1) {
                n = static_cast<std::size_t>(std::min<std::uint64_t>(room, e.size - partOffset_));
                file_.read(out + written, static_cast<std::streamsize>(n));
                if (static_cast<std::size_t>(file_.gcount()) != n) throw std::runtime_error(e.path.string() + " is shorter than when the archive began");
                if (partOffset_ + n == e.size) {
                    file_.close();
                    part_ = 2;
                    partOffset_ = 0;
                    offset_ += n;
                    written += n;
                    continue;
                }
            } else {
                const std::uint64_t pad = padded(e.size) - e.size;
                n = static_cast<std::size_t>(std::min<std::uint64_t>(room, pad - partOffset_));
                std::memset(out + written, 0, n);
                if (partOffset_ + n == pad) {
                    part_ = 0;
                    partOffset_ = 0;
                    ++entry_;
                    offset_ += n;
                    written += n;
                    continue;
                }
            }
            partOffset_ += n;
        }
        offset_ += n;
        written += n;
    }
    return written;
}

} // namespace glyphcast::service