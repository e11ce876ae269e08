// libFuzzer target for following a file while it is written (ParticleSource::refresh): the
// input is a format byte (LAMMPS dump, DCD, a LAMMPS file series, a gzip or zstd LAMMPS dump) and then a script of writes,
// each an operation byte, a 2-byte little-endian length and that many bytes: append them, cut the file
// to a fraction of its size and append them, or rewrite it with them. After each write the
// source is refreshed and its newest frame and first frame loaded. Any DataError is fine; a
// crash, a hang, a read past the file or a leak is not.
#include "renderer/data/ParticleSource.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace {

std::string scratchDir() {
    const char* base = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    const std::string dir = std::string(base) + "/glyphcast-follow-fuzz-" + std::to_string(getpid());
    std::filesystem::create_directories(dir);
    return dir;
}

void write(const std::string& path, const char* mode, std::string_view bytes) {
    if (std::FILE* f = std::fopen(path.c_str(), mode)) {
        std::fwrite(bytes.data(), 1, bytes.size(), f);
        std::fclose(f);
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace glyphcast::data;
    if (size < 1) return 0;
    static const std::string dir = scratchDir();
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) std::filesystem::remove(e.path(), ec);
    const int kind = data[0] % 5;  // 0: LAMMPS dump, 1: DCD, 2: series of LAMMPS dumps, 3: gzip, 4: zstd LAMMPS dump
    const std::string file = dir + (kind == 1 ? "/run.dcd" : kind == 3 ? "/dump.lammpstrj.gz" : kind == 4 ? "/dump.lammpstrj.zst" : "/dump.lammpstrj");
    std::size_t at = 1;
    auto piece = [&](std::string_view& out, std::uint8_t& op) {
        if (size - at < 3) return false;
        op = data[at];
        const std::size_t n = std::min<std::size_t>(data[at + 1] | static_cast<std::size_t>(data[at + 2]) << 8, size - at - 3);
        out = std::string_view(reinterpret_cast<const char*>(data) + at + 3, n);
        at += 3 + n;
        return true;
    };
    std::string_view bytes;
    std::uint8_t op = 0;
    if (!piece(bytes, op)) return 0;
    int seriesFiles = 0;
    auto seriesFile = [&]() { return dir + "/dump." + std::to_string(seriesFiles++) + ".lammpstrj"; };
    write(kind == 2 ? seriesFile() : file, "wb", bytes);
    auto opened = openSource(kind == 2 ? dir + "/dump.*.lammpstrj?format=lammps" : file + (kind == 1 ? "?format=dcd" : "?format=lammps"));
    auto* source = std::get_if<std::unique_ptr<ParticleSource>>(&opened);
    if (!source) return 0;
    for (int step = 0; step < 8 && piece(bytes, op); ++step) {
        if (kind == 2) {
            write(op % 2 ? seriesFile() : dir + "/dump." + std::to_string(std::max(seriesFiles - 1, 0)) + ".lammpstrj", op % 2 ? "wb" : "ab", bytes);
        } else if (op % 3 == 0) {
            write(file, "ab", bytes);
        } else if (op % 3 == 1) {
            const auto now = std::filesystem::file_size(file, ec);
            if (!ec) std::filesystem::resize_file(file, now * (op >> 2) / 64, ec);
            write(file, "ab", bytes);
        } else {
            write(file, "wb", bytes);
        }
        try {
            (*source)->refresh();
        } catch (const DataError&) {
        }
        const std::size_t frames = (*source)->frameCount();
        if (frames > 0) {
            (void)loadFrame(**source, frames - 1, {});
            (void)loadFrame(**source, 0, {});
        }
    }
    return 0;
}
