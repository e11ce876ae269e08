#include "renderer/data/MappedFile.h"

#include "renderer/data/DataError.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

namespace glyphcast::data {

MappedFile::MappedFile(const std::string& path) : path_(path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw DataError(path, "", std::string("cannot open: ") + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        throw DataError(path, "", "not a regular file");
    }
    size_ = static_cast<std::size_t>(st.st_size);
    if (size_ > 0) {
        void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
        if (p == MAP_FAILED) {
            const int err = errno;
            ::close(fd);
            throw DataError(path, "", std::string("cannot map: ") + std::strerror(err));
        }
        data_ = static_cast<const char*>(p);
    }
    fd_ = fd;
}

MappedFile::MappedFile(MappedFile&& other) noexcept : path_(std::move(other.path_)), data_(other.data_), size_(other.size_), fd_(other.fd_) {
    other.data_ = nullptr;
    other.size_ = 0;
    other.fd_ = -1;
}

MappedFile& MappedFile::operator=(MappedFile&& other) noexcept {
    if (this != &other) {
        release();
        path_ = std::move(other.path_);
        data_ = other.data_;
        size_ = other.size_;
        fd_ = other.fd_;
        other.data_ = nullptr;
        other.size_ = 0;
        other.fd_ = -1;
    }
    return *this;
}

std::size_t MappedFile::currentSize() const {
    struct stat st {};
    if (::fstat(fd_, &st) != 0) throw DataError(path_, "", std::string("cannot check the file: ") + std::strerror(errno));
    return static_cast<std::size_t>(st.st_size);
}

void MappedFile::requireIntact() const {
    if (fd_ < 0) return;
    const std::size_t now = currentSize();
    if (now < size_)
        throw DataError(path_, "", "the file was cut or rewritten since it was read (" + std::to_string(size_) + " bytes then, " + std::to_string(now) +
                                       " now); open the data set again");
}

bool MappedFile::grow() {
    if (fd_ < 0) return false;
    requireIntact();
    const std::size_t now = currentSize();
    if (now == size_) return false;
    void* p = data_ ? ::mremap(const_cast<char*>(data_), size_, now, MREMAP_MAYMOVE) : ::mmap(nullptr, now, PROT_READ, MAP_PRIVATE, fd_, 0);
    if (p == MAP_FAILED) throw DataError(path_, "", std::string("cannot map what was appended: ") + std::strerror(errno));
    data_ = static_cast<const char*>(p);
    size_ = now;
    return true;
}

std::uint64_t MappedFile::hash(std::size_t offset, std::size_t length) const {
    std::uint64_t h = 14695981039346656037ull;  // FNV-1a
    const std::size_t begin = std::min(offset, size_), end = std::min(size_, begin + length);
    for (std::size_t i = begin; i < end; ++i) h = (h ^ static_cast<unsigned char>(data_[i])) * 1099511628211ull;
    return h;
}

MappedFile::~MappedFile() { release(); }

void MappedFile::release() {
    if (data_) ::munmap(const_cast<char*>(data_), size_);
    if (fd_ >= 0) ::close(fd_);
    data_ = nullptr;
    size_ = 0;
    fd_ = -1;
}

void MappedFile::adviseSequential() const {
    if (data_) ::madvise(const_cast<char*>(data_), size_, MADV_SEQUENTIAL);
}

} // namespace glyphcast::data
