// libFuzzer target for the movie archive's inputs: entry names and sizes as a job's frames give
// them, and files that may be shorter than their entry says. The archive is exactly its
// promised size, or the stream refuses with an exception; never a crash.
#include "server/service/Tar.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using glyphcast::service::TarStream;
    static const std::string dir = [] {
        const std::string d = std::string(access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp") + "/glyphcast-tar-fuzz-" + std::to_string(getpid());
        std::filesystem::create_directories(d);
        return d;
    }();
    // Records of: name length (1 byte), name, stated size (2 bytes), actual size (2 bytes).
    std::vector<TarStream::Entry> entries;
    std::size_t at = 0;
    while (at < size && entries.size() < 8) {
        const std::size_t nameLength = data[at++];
        if (at + nameLength + 4 > size) break;
        std::string name(reinterpret_cast<const char*>(data) + at, nameLength);
        at += nameLength;
        const std::uint64_t stated = (data[at] | (data[at + 1] << 8)) & 0x1fff, actual = (data[at + 2] | (data[at + 3] << 8)) & 0x1fff;  // up to 8 KiB: many runs
        at += 4;
        const std::string file = dir + "/" + std::to_string(entries.size());
        static const std::vector<char> bytes(65536, 'x');
        if (FILE* f = std::fopen(file.c_str(), "wb")) {
            std::fwrite(bytes.data(), 1, static_cast<std::size_t>(actual), f);
            std::fclose(f);
        }
        entries.push_back({std::move(name), file, stated});
    }
    try {
        TarStream tar(entries, 1700000000);
        std::vector<char> chunk(257 + size % 4096);  // odd read sizes, as the HTTP layer never asks byte by byte
        std::uint64_t total = 0;
        while (!tar.done()) {
            const std::size_t n = tar.read(chunk.data(), chunk.size());
            if (n == 0) break;
            total += n;
        }
        if (total != tar.size()) std::abort();  // a promised Content-Length not kept
    } catch (const std::invalid_argument&) {
    } catch (const std::runtime_error&) {
    }
    return 0;
}
