// libFuzzer target for every data loader: the first byte picks the format (MMPLD, LAMMPS dump,
// XYZ, GRO, PDB, DCD, H5MD, AMBER NetCDF; the text ones plain, gzip or zstd, found by content),
// the rest is the file. H5MD and NetCDF run our reading of what libhdf5 and libnetcdf decode,
// and those libraries' own parsers on the mutated bytes. Opening and loading every frame (with and without a
// colouring) may refuse the file with a DataError, never crash, hang or read past it. A data
// spec's text (its ?params) is parsed too. The file goes to tmpfs, as the loaders map files.
#include "renderer/data/ParticleSource.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <string>
#include <unistd.h>

namespace {

std::string scratchFile() {
    const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    return std::string(dir) + "/glyphcast-fuzz-" + std::to_string(getpid());
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace glyphcast::data;
    if (size < 1) return 0;
    static const char* const kFormats[] = {"mmpld", "lammps", "xyz", "gro", "pdb", "dcd", "h5md", "netcdf"};
    const std::string_view body(reinterpret_cast<const char*>(data) + 1, size - 1);
    if (data[0] >= 250) {  // a data spec's text: parsed and applied, never opened (it may ask for 10^9 atoms)
        LoadOptions options;
        std::size_t frame = 0;
        try {
            applySpecParams(parseDataSpec(body), options, frame);
        } catch (const DataError&) {
        }
        return 0;
    }
    static const std::string path = scratchFile();
    if (FILE* f = std::fopen(path.c_str(), "wb")) {
        std::fwrite(body.data(), 1, body.size(), f);
        std::fclose(f);
    }
    auto opened = openSource(path + "?format=" + kFormats[data[0] % std::size(kFormats)]);
    if (auto* source = std::get_if<std::unique_ptr<ParticleSource>>(&opened)) {
        const std::size_t frames = std::min<std::size_t>((*source)->frameCount(), 4);
        for (std::size_t k = 0; k < frames; ++k) {
            (void)loadFrame(**source, k, {});
            for (const std::string& column : (*source)->attributeNames()) {
                LoadOptions coloured;
                coloured.colourBy = column;
                (void)loadFrame(**source, k, coloured);
                break;
            }
        }
    }
    return 0;
}
