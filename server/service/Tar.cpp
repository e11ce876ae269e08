#include "server/service/Tar.h"

#include <archive.h>
#include <archive_entry.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace glyphcast::service {
namespace {

constexpr std::uint64_t kBlock = 512;
constexpr std::size_t kChunk = 64 * 1024;

std::uint64_t padded(std::uint64_t n) { return (n + kBlock - 1) / kBlock * kBlock; }

} // namespace

TarStream::TarStream(std::vector<Entry> entries, std::int64_t mtime) : entries_(std::move(entries)), mtime_(std::max<std::int64_t>(mtime, 0)) {
    for (const Entry& e : entries_) {
        if (e.name.empty() || e.name.size() > 100) throw std::invalid_argument("tar entry name must be 1..100 bytes: " + e.name);
        if (e.size >= (1ull << 33)) throw std::invalid_argument("tar entry over 8 GiB: " + e.name);
        size_ += kBlock + padded(e.size);
    }
    size_ += 2 * kBlock;
    archive_ = archive_write_new();
    if (!archive_) throw std::runtime_error("libarchive: out of memory");
    // Unblocked: each piece reaches take() as it is written and the end is not padded past
    // the two zero blocks, so the archive is exactly size_ bytes.
    if (archive_write_set_format_ustar(archive_) != ARCHIVE_OK || archive_write_set_bytes_per_block(archive_, 0) != ARCHIVE_OK ||
        archive_write_open2(archive_, this, nullptr, &TarStream::take, nullptr, nullptr) != ARCHIVE_OK) {
        const std::string why = archive_error_string(archive_) ? archive_error_string(archive_) : "cannot start an archive";
        archive_write_free(archive_);
        throw std::runtime_error("libarchive: " + why);
    }
}

TarStream::~TarStream() {
    if (!archive_) return;
    if (!closed_) archive_write_fail(archive_);  // abandoned midway: write no end blocks
    archive_write_free(archive_);
}

static_assert(std::is_same_v<la_ssize_t, std::ptrdiff_t>, "TarStream::take is libarchive's write callback");

std::ptrdiff_t TarStream::take(struct archive*, void* self, const void* data, std::size_t n) {
    auto& t = *static_cast<TarStream*>(self);
    const char* bytes = static_cast<const char*>(data);
    t.pending_.insert(t.pending_.end(), bytes, bytes + n);
    return static_cast<std::ptrdiff_t>(n);
}

void TarStream::fail(const std::string& what) const {
    const char* why = archive_error_string(archive_);
    throw std::runtime_error(what + (why ? std::string(": ") + why : std::string()));
}

void TarStream::step() {
    if (entry_ == entries_.size()) {
        if (archive_write_close(archive_) != ARCHIVE_OK) fail("libarchive: cannot end the archive");
        closed_ = true;
        return;
    }
    const Entry& e = entries_[entry_];
    if (!headerWritten_) {
        std::unique_ptr<archive_entry, decltype(&archive_entry_free)> h(archive_entry_new(), &archive_entry_free);
        archive_entry_set_pathname(h.get(), e.name.c_str());
        archive_entry_set_size(h.get(), static_cast<la_int64_t>(e.size));
        archive_entry_set_filetype(h.get(), AE_IFREG);
        archive_entry_set_perm(h.get(), 0644);
        archive_entry_set_mtime(h.get(), static_cast<time_t>(mtime_), 0);
        archive_entry_set_uname(h.get(), "glyphcast");
        archive_entry_set_gname(h.get(), "glyphcast");
        if (archive_write_header(archive_, h.get()) != ARCHIVE_OK) fail("libarchive: " + e.name);
        file_ = std::ifstream(e.path, std::ios::binary);
        if (!file_) throw std::runtime_error("cannot read " + e.path.string());
        headerWritten_ = true;
        entryDone_ = 0;
        return;
    }
    if (entryDone_ < e.size) {
        chunk_.resize(kChunk);
        const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, e.size - entryDone_));
        file_.read(chunk_.data(), static_cast<std::streamsize>(n));
        if (static_cast<std::size_t>(file_.gcount()) != n) throw std::runtime_error(e.path.string() + " is shorter than when the archive began");
        if (archive_write_data(archive_, chunk_.data(), n) != static_cast<la_ssize_t>(n)) fail("libarchive: " + e.name);
        entryDone_ += n;
        return;
    }
    if (archive_write_finish_entry(archive_) != ARCHIVE_OK) fail("libarchive: " + e.name);  // the padding
    file_.close();
    headerWritten_ = false;
    ++entry_;
}

std::size_t TarStream::read(char* out, std::size_t capacity) {
    std::size_t written = 0;
    while (written < capacity) {
        if (pendingAt_ == pending_.size()) {
            pending_.clear();
            pendingAt_ = 0;
            if (closed_) break;
            step();
            continue;
        }
        const std::size_t n = std::min(capacity - written, pending_.size() - pendingAt_);
        std::memcpy(out + written, pending_.data() + pendingAt_, n);
        pendingAt_ += n;
        written += n;
    }
    offset_ += written;
    if (offset_ > size_ || (closed_ && pendingAt_ == pending_.size() && offset_ != size_))
        throw std::runtime_error("libarchive wrote " + std::to_string(offset_) + " bytes of a " + std::to_string(size_) + "-byte archive");
    return written;
}

} // namespace glyphcast::service
