// glyphcast-render end to end, as a user runs it: one generated file per loader.

#include "renderer/data/Mmpld.h"
#include "renderer/data/Synthetic.h"
#include "server/encode/ImageFile.h"
#include "tests/support/TestSupport.h"

#include <boost/json.hpp>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <sys/wait.h>

namespace glyphcast {
namespace {

struct CliRun {
    int status;
    std::string output;
};

CliRun runTool(const std::string& exe, const std::string& args) {
    const std::string cmd = exe + " " + args + " 2>&1";
    CliRun r{-1, {}};
    if (std::FILE* p = popen(cmd.c_str(), "r")) {
        char buf[4096];
        while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) r.output.append(buf, n);
        const int s = pclose(p);
        r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    }
    return r;
}

CliRun runRender(const std::string& args) { return runTool(GLYPHCAST_RENDER_EXE, args); }

// The fraction of pixels that are not the default background (0.08, 0.09, 0.11).
double coverage(const view::Image& img) {
    std::uint64_t n = 0;
    for (std::size_t i = 0; i < img.rgba.size() / 4; ++i)
        n += (std::abs(img.rgba[4 * i] - 20) + std::abs(img.rgba[4 * i + 1] - 23) + std::abs(img.rgba[4 * i + 2] - 28)) > 6;
    return static_cast<double>(n) / static_cast<double>(img.width * img.height);
}

// 6 x 6 x 6 atoms, spacing 2.5 A, in the given text format.
std::string lattice(const std::string& format) {
    std::ostringstream s;
    const int n = 216;
    char line[128];
    if (format == "lammps") {
        s << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n" << n << "\nITEM: BOX BOUNDS pp pp pp\n0 15\n0 15\n0 15\nITEM: ATOMS id type xs ys zs\n";
        for (int i = 0; i < n; ++i) s << i + 1 << " " << 1 + i % 2 << " " << (i % 6) / 6.0 << " " << (i / 6 % 6) / 6.0 << " " << (i / 36) / 6.0 << "\n";
    } else if (format == "xyz") {
        s << n << "\nlattice\n";
        for (int i = 0; i < n; ++i) s << (i % 2 ? "Cu " : "O ") << (i % 6) * 2.5 << " " << (i / 6 % 6) * 2.5 << " " << (i / 36) * 2.5 << "\n";
    } else if (format == "gro") {
        s << "lattice\n" << n << "\n";
        for (int i = 0; i < n; ++i) {
            std::snprintf(line, sizeof line, "%5d%-5s%5s%5d%8.3f%8.3f%8.3f\n", i + 1, "SOL", i % 2 ? "OW" : "HW1", i + 1, (i % 6) * 0.25, (i / 6 % 6) * 0.25, (i / 36) * 0.25);
            s << line;
        }
        s << "   1.5   1.5   1.5\n";
    } else if (format == "pdb") {
        for (int i = 0; i < n; ++i) {
            std::snprintf(line, sizeof line, "ATOM  %5d  CA  ALA A%4d    %8.3f%8.3f%8.3f  1.00  0.00           C\n", i + 1, i + 1, (i % 6) * 2.5, (i / 6 % 6) * 2.5, (i / 36) * 2.5);
            s << line;
        }
    }
    return s.str();
}

TEST(RenderCli, EveryLoaderRendersAPicture) {
    test::TempDir dir;
    std::vector<std::pair<std::string, std::string>> inputs;  // (spec, expected format)
    for (const char* f : {"lammps", "xyz", "gro", "pdb"}) inputs.emplace_back(dir.write(std::string("lattice.") + f, lattice(f)), f);
    const std::string mmpld = dir.file("lattice.mmpld");
    data::mmpld::write(mmpld, {data::mmpld::frameFromParticles(data::generateSynthetic({"random", 300, 1, 2.0}))});
    inputs.emplace_back(mmpld, "mmpld");
    inputs.emplace_back("'synthetic:crack?n=20000'", "synthetic");
    for (const auto& [spec, format] : inputs) {
        const std::string out = dir.file(format + ".png");
        const CliRun r = runRender("--data " + spec + " --view iso --size 160x120 --out " + out);
        ASSERT_EQ(r.status, 0) << r.output;
        EXPECT_NE(r.output.find("(" + format + ","), std::string::npos) << r.output;
        EXPECT_NE(r.output.find("wrote     " + out), std::string::npos) << r.output;
        const view::Image img = encode::readImageFile(out);
        EXPECT_EQ(img.width, 160);
        EXPECT_EQ(img.height, 120);
        EXPECT_GT(coverage(img), 0.05) << format;
    }
}

TEST(RenderCli, JpegExrAndCameraJson) {
    test::TempDir dir;
    const std::string cam = R"('{"eye":[0,0,400],"target":[0,0,0],"fov":40}')";
    CliRun r = runRender("--data 'synthetic:random?n=5000' --camera " + cam + " --size 64x48 --out " + dir.file("a.jpg"));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(encode::readImageFile(dir.file("a.jpg")).width, 64);
    r = runRender("--data 'synthetic:random?n=5000' --view top --size 64x48 --out " + dir.file("a.exr"));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(encode::readImageFile(dir.file("a.exr")).height, 48);
}

// The culling flags change the speed and the statistics, never the picture (PNG is lossless);
// nor does the engine: the CPU renderer's is the GL path's but for silhouettes' rounding.
TEST(RenderCli, CullingModesGiveTheSamePicture) {
    test::TempDir dir;
    const std::string data = "--data 'synthetic:crack?n=30000' --view iso --size 200x150 --frames 2 --renderer gl --splat-threshold 0";
    const CliRun none = runRender(data + " --culling none --out " + dir.file("none.png"));
    ASSERT_EQ(none.status, 0) << none.output;
    const view::Image reference = encode::readImageFile(dir.file("none.png"));
    for (const std::string mode : {"--culling cell", "--culling vertex", "--culling both --cell-test queries", "--culling both --grid 8x4x2"}) {
        const std::string out = dir.file("culled.png");
        const CliRun r = runRender(data + " " + mode + " --out " + out);
        ASSERT_EQ(r.status, 0) << r.output;
        EXPECT_NE(r.output.find("culled "), std::string::npos) << r.output;
        // Equal-depth ties may flip a handful of pixels (CullingGLTest checks their depths).
        EXPECT_LE(test::compareImages(encode::readImageFile(out), reference, 0, 20, "cli-" + std::to_string(mode.size())).differing, 20u) << mode;
    }
    const CliRun cpu = runRender(data + " --renderer cpu --cpu-threads 2 --out " + dir.file("cpu.png"));
    ASSERT_EQ(cpu.status, 0) << cpu.output;
    EXPECT_NE(cpu.output.find("renderer  cpu: ray cast on 2 threads"), std::string::npos) << cpu.output;
    EXPECT_LE(test::compareImages(encode::readImageFile(dir.file("cpu.png")), reference, 2, 40, "cli-cpu").differing, 40u);
    const CliRun bad = runRender(data + " --renderer vulkan --out " + dir.file("x.png"));
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.output.find("--renderer must be auto, gl or cpu"), std::string::npos) << bad.output;
}

// The view state's colour and type options: a map and a range change the picture of a column,
// a hidden type leaves none of its pixels, and names it lacks are errors.
TEST(RenderCli, ColourMapsRangesAndHiddenTypes) {
    test::TempDir dir;
    const std::string data = "--data 'synthetic:ablation?n=20000' --view iso --size 160x120";
    auto render = [&](const std::string& options, const std::string& name) {
        const CliRun r = runRender(data + " " + options + " --out " + dir.file(name));
        EXPECT_EQ(r.status, 0) << r.output;
        return encode::readImageFile(dir.file(name));
    };
    const view::Image types = render("", "types.png");
    const view::Image height = render("--colour-by height", "height.png");
    const view::Image coolwarm = render("--colour-by height --colour-map coolwarm", "coolwarm.png");
    const view::Image narrow = render("--colour-by height --colour-map coolwarm --colour-range 0,1", "narrow.png");
    const auto differing = [](const view::Image& a, const view::Image& b) { return test::compareImages(a, b, 8, 0, "").differing; };
    EXPECT_GT(differing(height, types), 1000u);
    EXPECT_GT(differing(coolwarm, height), 1000u);
    EXPECT_GT(differing(narrow, coolwarm), 1000u);
    const view::Image hidden = render("--hide-types crystal", "hidden.png");
    EXPECT_GT(differing(hidden, types), 1000u) << "the crystal gone, the plume alone";
    const CliRun unknown = runRender(data + " --hide-types nope --out " + dir.file("x.png"));
    EXPECT_NE(unknown.status, 0);
    EXPECT_NE(unknown.output.find("--hide-types: the data has no type \"nope\""), std::string::npos) << unknown.output;
    const CliRun badRange = runRender(data + " --colour-by height --colour-range 2,1 --out " + dir.file("x.png"));
    EXPECT_NE(badRange.output.find("--colour-range needs LO,HI"), std::string::npos) << badRange.output;
}

// --positions 16bit: half the bytes a position, the move printed, the picture the float one but
// for silhouette pixels (HardCasesGLTest bounds the difference).
TEST(RenderCli, QuantizedPositionsSaveMemoryAndKeepThePicture) {
    test::TempDir dir;
    // Big enough that most cells hold several blocks (each block's lattice costs 28 B).
    const std::string data = "--data 'synthetic:crack?n=200000' --view iso --size 200x150 --frames 2";
    const CliRun f = runRender(data + " --out " + dir.file("float.png"));
    const CliRun q = runRender(data + " --positions 16bit --out " + dir.file("16bit.png"));
    ASSERT_EQ(f.status, 0) << f.output;
    ASSERT_EQ(q.status, 0) << q.output;
    EXPECT_NE(q.output.find("16-bit positions, largest move "), std::string::npos) << q.output;
    auto hostBytes = [](const std::string& out) {
        const std::size_t at = out.find(" B/particle on the host");
        return at == std::string::npos ? 0.0 : std::strtod(out.c_str() + out.rfind(' ', at - 1), nullptr);
    };
    EXPECT_LT(hostBytes(q.output), hostBytes(f.output) - 4.0) << f.output << q.output;
    EXPECT_LE(test::compareImages(encode::readImageFile(dir.file("16bit.png")), encode::readImageFile(dir.file("float.png")), 3, 15, "cli-16bit").differing, 15u);
}

TEST(RenderCli, BadArgumentsAndDataGetClearErrors) {
    test::TempDir dir;
    struct Case {
        std::string args;
        int status;
        const char* error;
    };
    const std::string out = " --out " + dir.file("x.png");
    for (const Case& c : {Case{"--data synthetic:crack --size 10" + out, 2, "--size needs WxH"},
                          Case{"--data synthetic:crack --view diagonal" + out, 2, "--view must be"},
                          Case{"--data synthetic:crack --out x.gif", 2, "--out must end in .png, .jpg or .exr"},
                          Case{"--data 'synthetic:crack?n=100' --camera '{\"eye\":[0,0,0],\"target\":[0,0,0]}'" + out, 2, "camera eye and target coincide"},
                          Case{"--data " + dir.file("nothing.dump") + out, 1, "no such file or data set"},
                          Case{"--data " + dir.write("bad.dump", "ITEM: TIMESTEP\nx\n") + out, 1, "line 2: timestep is not an integer"},
                          Case{"--data 'synthetic:crack?n=100' --frame 3" + out, 1, "synthetic data sets have one frame"},
                          Case{"--data 'synthetic:crack?n=100' --egl-device 99" + out, 1, "EGL device 99 does not exist"},
                          Case{"--data synthetic:crack --culling some" + out, 2, "--culling must be none, cell, vertex or both"},
                          Case{"--data synthetic:crack --cell-test guess" + out, 2, "--cell-test must be hzb or queries"},
                          Case{"--data synthetic:crack --grid 0" + out, 2, "--grid needs N, NxMxK"},
                          Case{"--data synthetic:crack --positions half" + out, 2, "--positions must be float or 16bit"},
                          Case{"--bogus" + out, 2, "unknown option --bogus"}}) {
        const CliRun r = runRender(c.args);
        EXPECT_EQ(r.status, c.status) << c.args << "\n" << r.output;
        EXPECT_NE(r.output.find(c.error), std::string::npos) << c.args << "\n" << r.output;
    }
}

std::string readText(const std::string& path) {
    std::ifstream in(path);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A moving camera's frames, one by one: a line each, and all of them in --stats-json.
TEST(RenderCli, PathReportsEachFramesStatistics) {
    test::TempDir dir;
    const std::string path = dir.file("orbit.json"), stats = dir.file("stats.json");
    std::ofstream(path) << R"({"orbit":{"axis":[0,1,0],"degrees":12,"duration":3}})";
    const CliRun r = runRender("--data 'synthetic:fcc?n=4000' --renderer gl --size 96x72 --path " + path + " --path-frames 4 --stats-json " + stats +
                               " --out " + dir.file("f%02d.png"));
    ASSERT_EQ(r.status, 0) << r.output;
    for (int k = 0; k < 4; ++k) EXPECT_NE(r.output.find("frame " + std::to_string(k) + " "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("frames    median of frames 2-4: frame "), std::string::npos) << r.output;
    const boost::json::value v = boost::json::parse(readText(stats));
    const boost::json::array& frames = v.as_array();
    ASSERT_EQ(frames.size(), 4u);
    for (const boost::json::value& f : frames) {
        const boost::json::object& o = f.as_object();
        EXPECT_GT(o.at("glyphs_drawn").to_number<double>(), 0.0);
        EXPECT_GT(o.at("frame_ms").to_number<double>(), 0.0);
        EXPECT_GE(o.at("cells_visible_percent").to_number<double>(), 0.0);
        EXPECT_LE(o.at("cells_visible_percent").to_number<double>(), 100.0);
        EXPECT_TRUE(o.at("gpu_ms").as_object().contains("fill"));
        // What the frame drew is what its line says, and it adds up.
        EXPECT_EQ(o.at("glyphs_drawn").to_number<double>(),
                  o.at("owners_drawn_first").to_number<double>() + o.at("glyphs_ray_cast").to_number<double>() + o.at("glyphs_splatted").to_number<double>());
    }
    EXPECT_EQ(frames[0].as_object().at("owners_drawn_first").to_number<double>(), 0.0) << "a first frame has no owners yet";
    EXPECT_GT(frames[3].as_object().at("owners_drawn_first").to_number<double>(), 0.0);
    // The CPU renderer's frames say what the ray cast did instead.
    const CliRun cpu = runRender("--data 'synthetic:fcc?n=4000' --renderer cpu --size 96x72 --path " + path + " --path-frames 4 --stats-json " + stats +
                                 " --out " + dir.file("c%02d.png"));
    ASSERT_EQ(cpu.status, 0) << cpu.output;
    EXPECT_NE(cpu.output.find("frame 3    ray cast 108 tiles"), std::string::npos) << cpu.output;  // 96 x 72 in tiles of 8 x 8
    const boost::json::value cpuStats = boost::json::parse(readText(stats));
    for (const boost::json::value& f : cpuStats.as_array()) {
        const boost::json::object& o = f.as_object();
        EXPECT_EQ(o.at("renderer").as_string(), "cpu");
        EXPECT_EQ(o.at("tiles").to_number<double>(), 108.0);
        EXPECT_GT(o.at("spheres_tested").to_number<double>(), 0.0);
        EXPECT_LE(o.at("tree_leaves").to_number<double>(), o.at("spheres_tested").to_number<double>() * 8);
    }
    const CliRun bad = runRender("--data synthetic:fcc --stats-json " + stats + " --out " + dir.file("a.png"));
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.output.find("--stats-json needs --path"), std::string::npos) << bad.output;
    const CliRun badFill = runRender("--data synthetic:fcc --hole-fill some --out " + dir.file("a.png"));
    EXPECT_EQ(badFill.status, 2);
    EXPECT_NE(badFill.output.find("--hole-fill must be runners-up, owner-blocks or off"), std::string::npos) << badFill.output;
}

// table8 measures every row with the camera held still and on 1- and 5-degree orbits.
TEST(BenchCli, Table8HasMovingCameraColumns) {
    test::TempDir dir;
    const std::string json = dir.file("t8.json");
    const CliRun r = runTool(GLYPHCAST_BENCH_EXE, "table8 --scale 0.002 --size 96 --frames 1 --sets D2 --views S-Best --orbit-frames 4 --json " + json);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("| data | view | still ms | still glyphs | 1 deg ms |"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("| D2 | S-Best | "), std::string::npos) << r.output;
    const boost::json::object root = boost::json::parse(readText(json)).as_object();
    EXPECT_EQ(root.at("orbit_frames").to_number<double>(), 4.0);
    const boost::json::object& row = root.at("rows").as_array().at(0).as_object();
    for (const char* column : {"both", "both_orbit_1deg", "both_orbit_5deg", "both_orbit_1deg_held", "both_orbit_5deg_held"}) {
        ASSERT_TRUE(row.contains(column)) << column;
        const boost::json::object& m = row.at(column).as_object();
        EXPECT_GT(m.at("median_ms").to_number<double>(), 0.0) << column;
        EXPECT_GT(m.at("median_glyphs_drawn").to_number<double>(), 0.0) << column;
        EXPECT_TRUE(m.at("last_frame").as_object().contains("cells_visible_percent")) << column;
    }
    // The CPU renderer beside them: the same camera held and orbiting, its rays' statistics.
    EXPECT_NE(r.output.find("| cpu renderer | cpu / both |"), std::string::npos) << r.output;
    for (const char* column : {"cpu", "cpu_orbit_1deg"}) {
        ASSERT_TRUE(row.contains(column)) << column;
        const boost::json::object& m = row.at(column).as_object();
        EXPECT_GT(m.at("median_ms").to_number<double>(), 0.0) << column;
        EXPECT_EQ(m.at("last_frame").at("renderer").as_string(), "cpu") << column;
        EXPECT_EQ(m.at("last_frame").at("tiles").to_number<double>(), 144.0) << column;  // 96 x 96 in tiles of 8 x 8
    }
    const CliRun bad = runTool(GLYPHCAST_BENCH_EXE, "table8 --orbit-frames 2");
    EXPECT_EQ(bad.status, 2);
    EXPECT_NE(bad.output.find("--orbit-frames 0 or 3..1000"), std::string::npos) << bad.output;
}

// glyphcast-bench memory keeps telling the truth about what a loaded set holds.
TEST(BenchCli, MemoryTableReportsBytesPerParticleOfEveryLoader) {
    const CliRun r = runTool(GLYPHCAST_BENCH_EXE, "memory --particles 3000");
    ASSERT_EQ(r.status, 0) << r.output;
    // Positions, types and the rest as kept, and 4 B of keys (ids or places: what a pick reads).
    EXPECT_NE(r.output.find("| synthetic crack (1 type) | 3000 | 16.00 / "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("| LAMMPS with a radius column | 3000 | 21.00 / "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("|   the same, radius=0.5 (per-particle radii dropped) | 3000 | 17.00 / "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("| MMPLD FLOAT_XYZR + RGBA8 | 3000 | 24.00 / "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("| id, position, type (2), radius |"), std::string::npos) << "LAMMPS keeps the file's ids";
    for (const char* loader : {"XYZ", "GRO", "PDB"}) EXPECT_NE(r.output.find(std::string("| ") + loader), std::string::npos) << loader;
}

// Quantized positions: 6 B a position plus the lattices, itemised, for a set of a useful size.
TEST(BenchCli, MemoryOfOneDataSetWithQuantizedPositions) {
    const CliRun r = runTool(GLYPHCAST_BENCH_EXE, "memory --data 'synthetic:crack?n=300000'");
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string row = "| synthetic:crack?n=300000 | 300000 | 16.00 / ";
    const std::size_t at = r.output.find(row);
    ASSERT_NE(at, std::string::npos) << r.output;
    const double quantized = std::strtod(r.output.c_str() + at + row.size(), nullptr);
    EXPECT_GT(quantized, 10.0);
    EXPECT_LT(quantized, 11.0) << "6 B offsets, 4 B keys and well under 1 B of lattices a particle";
    EXPECT_NE(r.output.find("host, 16-bit, B/particle: positions 6.00, lattices 0."), std::string::npos) << r.output;
}

// The accuracy table has a row for every knob, with quantized positions, and JSON that says so.
TEST(BenchCli, AccuracyTableCoversEveryKnob) {
    test::TempDir dir;
    const std::string json = dir.file("accuracy.json");
    const std::string plot = dir.file("accuracy.svg");
    const CliRun r = runTool(GLYPHCAST_BENCH_EXE, "accuracy --data 'synthetic:crack?n=5000' --data 'synthetic:liquid?n=3000' --size 96x72 --frames 1 "
                                                  "--orbit-frames 4 --drag-frames 2 --only render,positions,encoding,across,motion --json " + json + " --plot " + plot);
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* knob : {"| culling | both |", "| cell test | queries |", "| splat threshold | 2 px |", "| splat threshold, far | 4 px |",
                             "| splat threshold | 0.5 px (default) |",
                             "| positions | 16-bit |", "| positions | 16-bit, caching off |", "| PNG level 1 |",
                             "| JPEG 4:2:0 | q80 |", "| JPEG 4:4:4 | q95 |", "| resolution scale | 0.50 |"})
        EXPECT_NE(r.output.find(knob), std::string::npos) << knob << "\n" << r.output;
    EXPECT_EQ(r.output.find("| grid | 30^3 |"), std::string::npos) << "--only leaves the grids out";
    // Every data set from a near and a far view, its knobs and its drag, and the still after it.
    for (const char* set : {"synthetic:crack?n=5000", "synthetic:liquid?n=3000"})
        for (const char* view : {"near", "far"}) {
            const std::string at = std::string("| ") + set + " | " + view + " | ";
            for (const char* row : {"reference | all ray cast | ", "renderer | cpu ray caster | ", "renderer | cpu, 16-bit positions | ",
                                    "splat threshold | 0.5 px (default) | ", "splat threshold | 1 px | ", "positions | 16-bit | ",
                                    "JPEG 4:2:0 | q80 | ", "clipping | plane, capped | ", "clipping | plane, whole spheres | ", "ambient occlusion | screen-space | ",
                                    "rendered, before coding | ",
                                    "JPEG q80 (balanced) | ", "JPEG q60, half scale (fast) | ", "the still (PNG), 300 ms after the drag | "})
                EXPECT_NE(r.output.find(at + row), std::string::npos) << at + row << "\n" << r.output;
            // The reference against itself, and the default frame of a still camera: exact.
            for (const char* exact : {"reference | all ray cast | ", "splat threshold | 0.5 px (default) | "}) {
                const std::size_t line = r.output.find(at + exact);
                ASSERT_NE(line, std::string::npos);
                EXPECT_NE(r.output.substr(line, r.output.find('\n', line) - line).find("| exact | 1.0000 | 0.00% | 0.00% | 0 |"), std::string::npos)
                    << r.output.substr(line, r.output.find('\n', line) - line);
            }
        }
    EXPECT_NE(r.output.find("time to the still: "), std::string::npos);
    EXPECT_NE(r.output.find("The run took "), std::string::npos);
    // The plot has a panel for the first set's knobs and one a data set.
    std::ifstream svg(plot);
    const std::string drawing((std::istreambuf_iterator<char>(svg)), std::istreambuf_iterator<char>());
    for (const char* title : {">synthetic:crack?n=5000, view iso, every knob<", ">synthetic:crack?n=5000<", ">synthetic:liquid?n=3000<"})
        EXPECT_NE(drawing.find(title), std::string::npos) << title;
    EXPECT_NE(r.output.find("| culling | both | "), std::string::npos);
    std::ifstream in(json);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("\"knob\": \"positions\", \"setting\": \"16-bit\""), std::string::npos) << text;
    EXPECT_NE(text.find("\"quantized_bytes\": "), std::string::npos) << text;
    const boost::json::object root = boost::json::parse(text).as_object();
    const boost::json::array& views = root.at("views").as_array();
    ASSERT_EQ(views.size(), 4u) << "two sets, near and far";
    for (const boost::json::value& v : views) {
        EXPECT_GE(v.at("drag").as_array().size(), 3u);
        EXPECT_GT(v.at("still").at("render_ms").to_number<double>(), 0.0);
    }
    // Culling is exact: its rows say so (PSNR "exact", no pixel differs).
    for (const char* mode : {"none", "cell", "vertex", "both"}) {
        const std::size_t at = r.output.find(std::string("| culling | ") + mode + " | ");
        ASSERT_NE(at, std::string::npos) << mode;
        const std::string line = r.output.substr(at, r.output.find('\n', at) - at);
        EXPECT_NE(line.find("| exact | 1.0000 | 0.00% | 0.00% | 0 |"), std::string::npos) << line;
    }
}

} // namespace
} // namespace glyphcast
