// The movie archive on its own: libarchive writes it piece by piece as it is read, to exactly
// the size promised up front, and any tar reader takes it back.

#include "server/service/Tar.h"

#include "tests/support/TestSupport.h"

#include <archive.h>
#include <archive_entry.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <stdexcept>
#include <unistd.h>

namespace glyphcast {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
    const fs::path dir = test::outputDir() / ("tar-" + std::to_string(::getpid()) + "-" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

std::string bytesOf(std::size_t n, int seed) {
    std::string s(n, '\0');
    for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<char>((i * 131 + static_cast<std::size_t>(seed) * 7) & 0xff);
    return s;
}

// The archive read `chunk` bytes at a time, as the HTTP layer reads it.
std::string drain(service::TarStream& tar, std::size_t chunk) {
    std::string out;
    std::string buffer(chunk, '\0');
    while (!tar.done()) {
        const std::size_t n = tar.read(buffer.data(), buffer.size());
        if (n == 0) break;
        out.append(buffer.data(), n);
    }
    return out;
}

// Name -> contents, through libarchive's reader.
std::map<std::string, std::string> untar(const std::string& bytes) {
    std::map<std::string, std::string> files;
    archive* a = archive_read_new();
    archive_read_support_format_tar(a);
    EXPECT_EQ(archive_read_open_memory(a, bytes.data(), bytes.size()), ARCHIVE_OK);
    archive_entry* e = nullptr;
    while (archive_read_next_header(a, &e) == ARCHIVE_OK) {
        std::string body(static_cast<std::size_t>(archive_entry_size(e)), '\0');
        if (!body.empty()) {
            EXPECT_EQ(archive_read_data(a, body.data(), body.size()), static_cast<la_ssize_t>(body.size()));
        }
        files[archive_entry_pathname(e)] = body;
    }
    archive_read_free(a);
    return files;
}

TEST(TarStream, StreamsExactlyItsPromisedSizeAndReadsBackFileForFile) {
    const fs::path dir = scratch("roundtrip");
    const std::vector<std::size_t> sizes = {0, 1, 512, 513, 200003};  // empty, padded, exact, chunked
    std::vector<service::TarStream::Entry> entries;
    std::map<std::string, std::string> expected;
    for (std::size_t k = 0; k < sizes.size(); ++k) {
        const std::string name = "0000" + std::to_string(k) + ".png";
        const std::string body = bytesOf(sizes[k], static_cast<int>(k));
        std::ofstream(dir / name, std::ios::binary) << body;
        entries.push_back({name, dir / name, sizes[k]});
        expected[name] = body;
    }
    std::uint64_t promised = 1024;
    for (std::size_t s : sizes) promised += 512 + (s + 511) / 512 * 512;
    for (std::size_t chunk : {std::size_t{1000}, std::size_t{64 * 1024}}) {
        service::TarStream tar(entries, 1700000000);
        EXPECT_EQ(tar.size(), promised);
        const std::string bytes = drain(tar, chunk);
        EXPECT_TRUE(tar.done());
        ASSERT_EQ(bytes.size(), promised) << "read " << chunk << " at a time";
        EXPECT_EQ(bytes.substr(257, 6), std::string("ustar\0", 6)) << "a POSIX ustar header";
        EXPECT_EQ(bytes.substr(bytes.size() - 1024), std::string(1024, '\0')) << "two zero blocks end it";
        EXPECT_EQ(untar(bytes), expected);
    }
}

TEST(TarStream, RefusesWhatUstarCannotHoldAndAFileThatShrank) {
    const fs::path dir = scratch("refusals");
    std::ofstream(dir / "a.png", std::ios::binary) << bytesOf(100, 1);
    EXPECT_THROW(service::TarStream({{std::string(101, 'n'), dir / "a.png", 100}}), std::invalid_argument);
    EXPECT_THROW(service::TarStream({{"", dir / "a.png", 100}}), std::invalid_argument);
    EXPECT_THROW(service::TarStream({{"big", dir / "a.png", 1ull << 33}}), std::invalid_argument);

    service::TarStream shrank({{"a.png", dir / "a.png", 5000}});  // says 5000, holds 100
    std::string buffer(4096, '\0');
    EXPECT_THROW(while (!shrank.done()) shrank.read(buffer.data(), buffer.size()), std::runtime_error);

    service::TarStream missing({{"gone.png", dir / "gone.png", 10}});
    EXPECT_THROW(missing.read(buffer.data(), buffer.size()), std::runtime_error);

    // Abandoned after its first bytes (a client that hangs up): nothing more is written.
    service::TarStream abandoned({{"a.png", dir / "a.png", 100}});
    EXPECT_EQ(abandoned.read(buffer.data(), 10), 10u);
}

} // namespace
} // namespace glyphcast
