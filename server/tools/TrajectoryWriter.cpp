// glyphcast-bench trajectory: writes a synthetic trajectory (the crack, every atom vibrating
// about its place and the crack's two halves drawn apart a little each timestep) as LAMMPS
// text dumps or MMPLD, for the playback benchmarks and demonstrations. Each timestep is as a
// simulation writes it: the same atoms (ids 1..N) in the same order.

#include "renderer/data/Mmpld.h"
#include "renderer/data/Synthetic.h"
#include "server/tools/Bench.h"
#include "server/tools/CommandLine.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace glyphcast::tools {
namespace {

constexpr const char* kSynopsis = R"(usage: glyphcast-bench trajectory --out PATH [options]

Writes a synthetic trajectory: the crack of N atoms over T timesteps, each atom vibrating
about its place, the two halves drawn apart by 0.02 of the slab's height a timestep. As LAMMPS
text (dump custom: id type x y z c_pe, %g as LAMMPS prints; one file, or one file a timestep
when PATH holds a '*') or MMPLD (one file, one frame a timestep).)";

} // namespace

// Atom i's place at timestep t.
glm::vec3 trajectoryPosition(const data::ParticleSet& s, const protocol::Box3& box, std::size_t i, int t) {
    const glm::vec3 p = s.positions[i];
    const double height = box.hi.y - box.lo.y, mid = 0.5 * (box.lo.y + box.hi.y);
    const double phase = static_cast<double>(i % 9973) * 0.6180339887;
    const double jitter = 0.05 * std::sin(phase + 0.9 * t);
    const double apart = (p.y > mid ? 1.0 : -1.0) * 0.01 * height * t;
    return {p.x + static_cast<float>(jitter), p.y + static_cast<float>(apart + jitter), p.z + static_cast<float>(0.5 * jitter)};
}

int trajectory(const std::vector<std::string>& args) {
    CommandLine cl("glyphcast-bench trajectory", kSynopsis);
    cl.add()("out", CommandLine::value("PATH"), "the file to write (with '*' and lammps: one file a timestep, '*' its step number)")
        ("particles", CommandLine::value("N"), "atoms (default 1000000)")
        ("timesteps", CommandLine::value("T"), "timesteps (default 20)")
        ("every", CommandLine::value("K"), "step numbers 0, K, 2K, ... (default 100)")
        ("format", CommandLine::value("lammps|mmpld"), "what to write (default lammps)");
    cl.parse(args);
    const std::string out = cl.get("out", "");
    if (out.empty()) cl.fail("--out is required");
    const auto n = static_cast<std::uint64_t>(cl.integer("particles", 1, 1l << 34, 1000000));
    const int timesteps = static_cast<int>(cl.integer("timesteps", 1, 100000, 20));
    const long every = cl.integer("every", 1, 1l << 40, 100);
    const std::string format = cl.get("format", "lammps");
    if (format != "lammps" && format != "mmpld") cl.fail("--format must be lammps or mmpld");
    const data::ParticleSet s = data::generateSynthetic({"crack", n, 1, 2.0});
    const protocol::Box3 box = s.centreBounds().inflated(1.0);

    if (format == "mmpld") {
        std::vector<data::mmpld::Frame> frames;
        data::ParticleSet step = s;
        for (int t = 0; t < timesteps; ++t) {
            for (std::size_t i = 0; i < s.size(); ++i) step.positions[i] = trajectoryPosition(s, box, i, t);
            frames.push_back(data::mmpld::frameFromParticles(step));
        }
        data::mmpld::write(out, frames);
        std::printf("wrote %s: %d timesteps of %zu particles (MMPLD)\n", out.c_str(), timesteps, s.size());
        return 0;
    }
    const std::size_t star = out.find('*');
    std::FILE* f = star == std::string::npos ? std::fopen(out.c_str(), "w") : nullptr;
    if (star == std::string::npos && !f) cl.fail("cannot write " + out);
    for (int t = 0; t < timesteps; ++t) {
        const long step = every * t;
        if (star != std::string::npos) {
            const std::string path = out.substr(0, star) + std::to_string(step) + out.substr(star + 1);
            f = std::fopen(path.c_str(), "w");
            if (!f) cl.fail("cannot write " + path);
        }
        std::fprintf(f, "ITEM: TIMESTEP\n%ld\nITEM: NUMBER OF ATOMS\n%zu\nITEM: BOX BOUNDS pp pp pp\n%g %g\n%g %g\n%g %g\nITEM: ATOMS id type x y z c_pe\n", step,
                     s.size(), box.lo.x, box.hi.x, box.lo.y - 0.02 * timesteps * (box.hi.y - box.lo.y), box.hi.y + 0.02 * timesteps * (box.hi.y - box.lo.y),
                     box.lo.z, box.hi.z);
        for (std::size_t i = 0; i < s.size(); ++i) {
            const glm::vec3 p = trajectoryPosition(s, box, i, t);
            std::fprintf(f, "%zu %u %g %g %g %g\n", i + 1, s.typeOf(i) + 1, p.x, p.y, p.z, -3.36 + 0.001 * static_cast<double>((i + 37 * t) % 1000));
        }
        if (star != std::string::npos) std::fclose(f);
    }
    if (star == std::string::npos) std::fclose(f);
    std::printf("wrote %s: %d timesteps of %zu atoms (LAMMPS text)\n", out.c_str(), timesteps, s.size());
    return 0;
}

} // namespace glyphcast::tools
