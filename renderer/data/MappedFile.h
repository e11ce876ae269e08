#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace glyphcast::data {

// A read-only memory map of a whole file. Move-only; the view stays valid while it lives.
// Throws DataError when the file cannot be opened or mapped.
class MappedFile {
public:
    explicit MappedFile(const std::string& path);
    MappedFile(MappedFile&& other) noexcept;
    MappedFile& operator=(MappedFile&& other) noexcept;
    MappedFile(const MappedFile&) = delete;
    MappedFile& operator=(const MappedFile&) = delete;
    ~MappedFile();

    const std::string& path() const { return path_; }
    const char* data() const { return data_; }
    std::size_t size() const { return size_; }
    std::string_view view() const { return {data_, size_}; }

    // Tells the kernel the map will be read front to back (for large text files).
    void adviseSequential() const;

    // Throws DataError when the file was truncated or written since it was mapped: reading a
    // map past a file's new end is SIGBUS, so every frame load asks first (a change while a
    // frame loads is not caught).
    void requireUnchanged() const;

private:
    void release();
    std::string path_;
    const char* data_ = nullptr;
    std::size_t size_ = 0;
    int fd_ = -1;               // kept open to watch the mapped file itself
    long long mtimeNs_ = 0;     // its modification time when mapped
};

} // namespace glyphcast::data