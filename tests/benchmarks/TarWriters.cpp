// The movie archive's two writers on the same files, for tar_writers.sh: the hand-written
// ustar writer of commit cb77d59 (namespace oldtar, extracted by the script) and today's
// libarchive TarStream. Five archives a run, read 64 KiB at a time as the HTTP layer reads
// them; prints the median time, throughput and the process's peak RSS.
//   tar-writers old|new FOLDER
#include "TarOld.h"
#include "server/service/Tar.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

namespace fs = std::filesystem;

namespace {

template <class Tar>
double archiveMs(const std::vector<std::tuple<std::string, fs::path, std::uint64_t>>& files, std::uint64_t& total) {
    std::vector<typename Tar::Entry> entries;
    for (const auto& [name, path, size] : files) entries.push_back({name, path, size});
    const auto t0 = std::chrono::steady_clock::now();
    Tar tar(std::move(entries), 1700000000);
    std::vector<char> buffer(64 * 1024);
    total = 0;
    while (!tar.done()) total += tar.read(buffer.data(), buffer.size());
    if (total != tar.size()) std::printf("size mismatch: %llu of %llu\n", static_cast<unsigned long long>(total), static_cast<unsigned long long>(tar.size()));
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 3) return 2;
    const bool libarchive = std::string(argv[1]) == "new";
    const fs::path dir = argv[2];
    constexpr int kFiles = 300;
    constexpr std::size_t kBytes = 1 << 20;
    fs::create_directories(dir);
    std::vector<char> data(kBytes);
    for (std::size_t i = 0; i < kBytes; ++i) data[i] = static_cast<char>(i * 31);
    std::vector<std::tuple<std::string, fs::path, std::uint64_t>> files;
    for (int k = 0; k < kFiles; ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "%05d.png", k);
        const fs::path p = dir / name;
        const std::size_t size = kBytes - static_cast<std::size_t>(k);
        if (!fs::exists(p)) std::ofstream(p, std::ios::binary).write(data.data(), static_cast<std::streamsize>(size));
        files.emplace_back(name, p, size);
    }
    std::vector<double> ms;
    std::uint64_t total = 0;
    for (int r = 0; r < 5; ++r) ms.push_back(libarchive ? archiveMs<glyphcast::service::TarStream>(files, total) : archiveMs<oldtar::TarStream>(files, total));
    std::sort(ms.begin(), ms.end());
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    std::printf("%-12s %llu bytes  median %.1f ms (%.0f MB/s)  peak RSS %.1f MB\n", libarchive ? "libarchive" : "hand-written", static_cast<unsigned long long>(total), ms[2],
                static_cast<double>(total) / 1e3 / ms[2], static_cast<double>(ru.ru_maxrss) / 1024.0);
}
