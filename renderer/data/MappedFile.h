#pragma once

#include <cstddef>
#include <cstdint>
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

    // Throws DataError when the file is now shorter than its map: reading a map past a file's
    // new end is SIGBUS, so every frame load asks first (a cut while a frame loads is not
    // caught). A file that grew is intact: what was mapped is still there.
    void requireIntact() const;

    // Maps what was appended since the file was mapped (or last grown): true when it grew.
    // Throws DataError when it is shorter than its map. Views taken before are invalid after a
    // grow; the caller makes sure nobody reads the map meanwhile.
    bool grow();

    // A hash of bytes [offset, offset + length) of the map (clamped to it), to recognise a file
    // rewritten in place when it grows again.
    std::uint64_t hash(std::size_t offset, std::size_t length) const;

private:
    void release();
    std::string path_;
    const char* data_ = nullptr;
    std::size_t size_ = 0;
    int fd_ = -1;  // kept open to watch the mapped file itself
    std::size_t currentSize() const;
};

} // namespace glyphcast::data