// Compressed dumps: gzip with inflate checkpoints, zstd, recognised by content, read like the
// plain text they decompress to; cut and corrupt files; and (where Debian's lammps is installed)
// the real output of LAMMPS's dump custom/gz, custom/zstd and xyz/gz.
#include "renderer/data/Compressed.h"
#include "renderer/data/ParticleSource.h"
#include "tests/renderer/LoaderTestUtil.h"
#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>
#include <zlib.h>
#include <zstd.h>

#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

namespace glyphcast {
namespace {

using test::loadError;
using test::loadSet;

// One gzip member of `text` (zlib's gzip wrapper, windowBits 31).
std::string gzip(const std::string& text, int level = 6) {
    z_stream s{};
    EXPECT_EQ(deflateInit2(&s, level, Z_DEFLATED, 31, 8, Z_DEFAULT_STRATEGY), Z_OK);
    std::string out(deflateBound(&s, static_cast<uLong>(text.size())) + 64, '\0');
    s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
    s.avail_in = static_cast<uInt>(text.size());
    s.next_out = reinterpret_cast<Bytef*>(out.data());
    s.avail_out = static_cast<uInt>(out.size());
    EXPECT_EQ(deflate(&s, Z_FINISH), Z_STREAM_END);
    out.resize(s.total_out);
    deflateEnd(&s);
    return out;
}

std::string zstd(const std::string& text, int level = 3) {
    std::string out(ZSTD_compressBound(text.size()), '\0');
    const std::size_t n = ZSTD_compress(out.data(), out.size(), text.data(), text.size(), level);
    EXPECT_FALSE(ZSTD_isError(n));
    out.resize(n);
    return out;
}

std::string header(std::uint64_t step, std::uint64_t atoms) {
    return "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n" + std::to_string(atoms) +
           "\nITEM: BOX BOUNDS pp pp pp\n0 40\n0 40\n0 40\nITEM: ATOMS id type x y z c_pe\n";
}

// A dump of `steps` timesteps of `atoms` atoms in random order with random positions: text of
// about 45 bytes an atom, little of it repeated, so it compresses as real dumps do.
std::string dump(int steps, int atoms, unsigned seed = 5) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 40.0);
    std::ostringstream out;
    out.precision(9);
    std::vector<int> ids(static_cast<std::size_t>(atoms));
    for (int i = 0; i < atoms; ++i) ids[static_cast<std::size_t>(i)] = i + 1;
    for (int t = 0; t < steps; ++t) {
        out << header(static_cast<std::uint64_t>(t) * 50, static_cast<std::uint64_t>(atoms));
        std::shuffle(ids.begin(), ids.end(), rng);
        for (int id : ids) out << id << ' ' << (id % 3 + 1) << ' ' << u(rng) << ' ' << u(rng) << ' ' << u(rng) << ' ' << -u(rng) * 0.1 << '\n';
    }
    return out.str();
}

// Every particle the same: positions, types (by name), keys, the colour column.
void expectSameSet(const data::ParticleSet& a, const data::ParticleSet& b) {
    ASSERT_EQ(a.size(), b.size());
    ASSERT_EQ(a.types.size(), b.types.size());
    for (std::size_t t = 0; t < a.types.size(); ++t) EXPECT_EQ(a.types[t].name, b.types[t].name);
    EXPECT_EQ(a.origin, b.origin);
    EXPECT_EQ(a.keys, b.keys);
    std::size_t differing = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        differing += a.positions[i] != b.positions[i] || a.typeOf(i) != b.typeOf(i) ||
                     (a.attribute && b.attribute && a.attribute->values[i] != b.attribute->values[i]);
    EXPECT_EQ(differing, 0u);
}

data::ParticleSet load(data::ParticleSource& s, std::size_t frame, unsigned threads = 0, const std::string& colourBy = "c_pe") {
    return test::loadKeyed(s, frame, colourBy, threads);
}

// Reads every line through the scan, as a loader's index does; returns the text it saw.
std::string scanAll(data::CompressedText& z) {
    data::text::StreamCursor cur = z.scan();
    std::string seen;
    while (!cur.atEnd()) {
        seen += cur.next();
        seen += '\n';
    }
    return seen;
}

TEST(Compressed, GzipCheckpointsReadAnyRangeWithoutInflatingFromTheStart) {
    // ~11 MB of text: three checkpoints past the first (every 4 MiB), ranges across them.
    const std::string text = dump(2, 120000);
    test::TempDir dir;
    const std::string path = dir.write("d.gz", gzip(text, 1));
    data::MappedFile file(path);
    data::CompressedText z(file, data::Compression::Gzip);
    EXPECT_EQ(scanAll(z), text);
    EXPECT_GE(z.entryPoints(), text.size() / data::CompressedText::kSpan);
    std::mt19937 rng(3);
    for (int i = 0; i < 12; ++i) {
        std::uint64_t a = rng() % text.size(), b = rng() % text.size();
        if (a > b) std::swap(a, b);
        for (unsigned threads : {1u, 3u}) {
            std::string got;
            z.read(a, b, got, threads);
            EXPECT_TRUE(got == text.substr(a, b - a)) << "bytes " << a << ".." << b << " on " << threads << " threads";
        }
    }
    std::string tail;
    z.read(text.size() - 10, text.size(), tail);
    EXPECT_EQ(tail, text.substr(text.size() - 10));
}

TEST(Compressed, GzipMembersOneAfterAnotherAreOneText) {
    // A run appended to a gzipped dump (`cat a.gz b.gz`): one text across the members.
    const std::string first = dump(1, 3000, 1), second = dump(2, 3000, 2);
    test::TempDir dir;
    const std::string path = dir.write("two.lammpstrj.gz", gzip(first) + gzip(second));
    data::MappedFile file(path);
    data::CompressedText z(file, data::Compression::Gzip);
    EXPECT_EQ(scanAll(z), first + second);
    std::string across;
    z.read(first.size() - 100, first.size() + 100, across);
    EXPECT_EQ(across, (first + second).substr(first.size() - 100, 200));
    auto src = test::openOrThrow(path);
    EXPECT_EQ(src->frameCount(), 3u);
}

TEST(Compressed, ZstdFramesAreWaysInAndReadsInAnyOrderAreTheText) {
    const std::string a = dump(1, 4000, 1), b = dump(1, 4000, 2);
    test::TempDir dir;
    const std::string path = dir.write("d.zst", zstd(a) + zstd(b));
    data::MappedFile file(path);
    data::CompressedText z(file, data::Compression::Zstd);
    const std::string text = a + b;
    EXPECT_EQ(scanAll(z), text);
    EXPECT_EQ(z.entryPoints(), 2u);
    // Forward, backward and across the frame boundary.
    for (auto [from, to] : std::vector<std::pair<std::size_t, std::size_t>>{{10, 5000}, {5000, 90000}, {3, 40}, {a.size() - 7, a.size() + 7}, {a.size() + 9, text.size()}}) {
        std::string got;
        z.read(from, to, got);
        EXPECT_TRUE(got == text.substr(from, to - from)) << from << ".." << to;
    }
}

TEST(Compressed, DumpsAreRecognisedByContentAndLoadAsTheirPlainText) {
    const std::string text = dump(3, 20000);
    test::TempDir dir;
    const std::string plain = dir.write("run.lammpstrj", text);
    // No telling extension: what they decompress to names them.
    const std::string gz = dir.write("run.data", gzip(text)), zs = dir.write("run.bin", zstd(text));
    auto p = test::openOrThrow(plain), g = test::openOrThrow(gz), s = test::openOrThrow(zs);
    EXPECT_EQ(g->format(), "lammps");
    EXPECT_EQ(s->format(), "lammps");
    ASSERT_EQ(g->frameCount(), 3u);
    ASSERT_EQ(s->frameCount(), 3u);
    EXPECT_TRUE(g->followable()) << "gzip is followed from its checkpoints";
    EXPECT_TRUE(s->followable()) << "zstd is followed from a paused reader or its frame's start";
    for (std::size_t f : {2u, 0u, 1u}) {
        const data::ParticleSet ref = load(*p, f);
        expectSameSet(load(*g, f, 1), ref);
        expectSameSet(load(*g, f, 4), ref);
        expectSameSet(load(*s, f), ref);
        EXPECT_EQ(g->frameLabel(f).step, p->frameLabel(f).step);
    }
    // XYZ too.
    const std::string xyz = "3\nProperties=species:S:1:pos:R:3\nC 1 2 3\nO 4 5 6\nC 7 8 9\n2\n\nH 0 0 0\nH 1 1 1\n";
    const std::string xz = dir.write("m.xyz.gz", gzip(xyz));
    auto x = test::openOrThrow(xz);
    EXPECT_EQ(x->format(), "xyz");
    ASSERT_EQ(x->frameCount(), 2u);
    EXPECT_EQ(loadSet(xz, 0).positions[2], glm::vec3(7, 8, 9));
    EXPECT_EQ(loadSet(xz, 1).size(), 2u);
}

TEST(Compressed, ACutFileOffersItsCompleteTimestepsAndACorruptOneSaysWhere) {
    const std::string text = dump(4, 20000);
    const std::string packed = gzip(text);
    test::TempDir dir;
    // Cut at 80%: a dump still being written (or copied). The complete timesteps load.
    const std::string cut = dir.write("cut.lammpstrj.gz", packed.substr(0, packed.size() * 8 / 10));
    auto c = test::openOrThrow(cut);
    EXPECT_EQ(c->frameCount(), 3u);
    auto plain = test::openOrThrow(dir.write("p.lammpstrj", text));
    expectSameSet(load(*c, 2), load(*plain, 2));
    const std::string zcut = dir.write("cut.lammpstrj.zst", zstd(text).substr(0, zstd(text).size() * 8 / 10));
    EXPECT_EQ(test::openOrThrow(zcut)->frameCount(), 3u);
    // Cut inside the last timestep's last line: its number may be cut in half, so that timestep
    // is not offered (a plain dump indexes whole lines only; so does a compressed one).
    const std::string lastLineCut = text.substr(0, text.size() - 3);
    for (const auto& [name, bytes] : std::vector<std::pair<std::string, std::string>>{{"l.lammpstrj.gz", gzip(lastLineCut)}, {"l.lammpstrj.zst", zstd(lastLineCut)}}) {
        // Compressed whole, then its stream cut: drop the trailer (gzip: every byte of text still
        // comes out, the half line included, which is what this checks) or the last bytes (zstd:
        // its last block then gives nothing, so that case holds however lines are counted).
        const std::string truncated = bytes.substr(0, bytes.size() - (name.back() == 'z' ? 8 : 4));
        auto src = test::openOrThrow(dir.write(name, truncated));
        EXPECT_EQ(src->frameCount(), 3u) << name;
    }
    // A complete file whose last line has no newline is read whole, as plain text is.
    EXPECT_EQ(test::openOrThrow(dir.write("whole.lammpstrj.gz", gzip(text.substr(0, text.size() - 1))))->frameCount(), 4u);
    // Garbage in the middle of the stream: an error, never a crash. Deflate has no check but
    // the CRC at the member's end, so the text it makes may be what fails first.
    for (const auto& [name, bytes] : std::vector<std::pair<std::string, std::string>>{{"bad.lammpstrj.gz", packed}, {"bad.lammpstrj.zst", zstd(text)}}) {
        std::string broken = bytes;
        for (std::size_t i = broken.size() / 2; i < broken.size() / 2 + 64; ++i) broken[i] = static_cast<char>(broken[i] ^ 0x5a);
        const std::string error = loadError(dir.write(name, broken));
        EXPECT_TRUE(error.find("corrupt") != std::string::npos || error.find("line ") != std::string::npos) << error;
    }
    // A damaged header (an unknown compression method) says it is corrupt, and where.
    std::string badHeader = packed;
    badHeader[2] = 9;
    EXPECT_NE(loadError(dir.write("header.lammpstrj.gz", badHeader)).find("corrupt gzip data near compressed byte"), std::string::npos)
        << loadError(dir.file("header.lammpstrj.gz"));
    // Only a gzip header: no timestep.
    EXPECT_NE(loadError(dir.write("empty.gz", packed.substr(0, 10)) + "?format=lammps").find("not a LAMMPS dump"), std::string::npos);
}

// A compressed dump written as LAMMPS writes it: its stream flushed after each piece, finished
// only when the run ends (gzip: zlib's gzwrite + gzflush; zstd: ZSTD_compressStream2 with
// ZSTD_e_flush, then ZSTD_e_end).
class StreamWriter {
public:
    StreamWriter(const std::string& path, bool zstdCodec) : zstd_(zstdCodec), path_(path) {
        if (zstd_) {
            cctx_ = ZSTD_createCCtx();
            out_.open(path, std::ios::binary);
        } else {
            gz_ = gzopen(path.c_str(), "wb");
        }
    }
    ~StreamWriter() { close(); }
    void write(std::string_view text, bool last = false) {
        if (!zstd_) {
            gzwrite(gz_, text.data(), static_cast<unsigned>(text.size()));
            gzflush(gz_, Z_SYNC_FLUSH);
            return;
        }
        std::string buffer(ZSTD_CStreamOutSize(), '\0');
        ZSTD_inBuffer in{text.data(), text.size(), 0};
        for (;;) {
            ZSTD_outBuffer o{buffer.data(), buffer.size(), 0};
            const std::size_t left = ZSTD_compressStream2(cctx_, &o, &in, last ? ZSTD_e_end : ZSTD_e_flush);
            out_.write(buffer.data(), static_cast<std::streamsize>(o.pos));
            if (left == 0 && in.pos == in.size) break;
        }
        out_.flush();
    }
    void close() {
        if (gz_) gzclose(gz_);
        gz_ = nullptr;
        if (cctx_) {
            write("", true);
            ZSTD_freeCCtx(cctx_);
            cctx_ = nullptr;
            out_.close();
        }
    }

private:
    bool zstd_;
    std::string path_;
    gzFile gz_ = nullptr;
    ZSTD_CCtx* cctx_ = nullptr;
    std::ofstream out_;
};

TEST(Compressed, ADumpStillBeingWrittenGainsItsTimestepsAsTheyLand) {
    // Timesteps of ~2.7 MB of text, so resuming a gzip scan after the second starts from an
    // inflate checkpoint inside the text (every 4 MiB), not from the start; a zstd one resumes
    // from the reader a load of the newest timestep left at its end, or from the frame's start.
    const std::string text = dump(5, 60000);
    std::vector<std::size_t> starts;
    for (std::size_t at = text.find("ITEM: TIMESTEP"); at != std::string::npos; at = text.find("ITEM: TIMESTEP", at + 1)) starts.push_back(at);
    starts.push_back(text.size());
    test::TempDir dir;
    auto plain = test::openOrThrow(dir.write("plain.lammpstrj", text));
    for (const bool zstdCodec : {false, true}) {
        SCOPED_TRACE(zstdCodec ? "zstd" : "gzip");
        const std::string path = dir.file(zstdCodec ? "run.lammpstrj.zst" : "run.lammpstrj.gz");
        StreamWriter out(path, zstdCodec);
        auto append = [&](std::size_t from, std::size_t to) { out.write(std::string_view(text).substr(from, to - from)); };
        append(starts[0], starts[2]);
        auto src = test::openOrThrow(path);
        ASSERT_TRUE(src->followable());
        EXPECT_EQ(src->frameCount(), 2u);
        const std::size_t half = (starts[2] + starts[3]) / 2 + 7;  // inside a line
        append(starts[2], half);
        EXPECT_EQ(src->refresh(), 0u) << "half a timestep waits";
        append(half, starts[4]);
        EXPECT_EQ(src->refresh(), 2u);
        for (std::size_t f : {3u, 2u, 0u}) expectSameSet(load(*src, f), load(*plain, f));
        load(*src, 3);  // follow-latest shows the newest: its reader pauses at the end
        append(starts[4], starts[5]);
        out.close();  // the run ends: gzip's trailer, zstd's last block
        EXPECT_EQ(src->refresh(), 1u);
        expectSameSet(load(*src, 4), load(*plain, 4));
        EXPECT_EQ(src->frameLabel(4).step, 200u);
        // A run restarted into the same file rewrites it: an error for the data set, which keeps it.
        { std::ofstream(path, std::ios::binary) << (zstdCodec ? zstd(dump(6, 60000, 9)) : gzip(dump(6, 60000, 9))); }
        EXPECT_THROW(src->refresh(), data::DataError);
        EXPECT_TRUE(std::holds_alternative<data::DataError>(data::loadFrame(*src, 0, {})));
    }
}

#ifdef GLYPHCAST_LAMMPS_EXE
// Debian's lammps writes the same run as dump custom, custom/gz, custom/zstd, xyz and xyz/gz.
TEST(Compressed, RealLammpsOutputMatchesItsPlainDump) {
    test::TempDir dir;
    std::ofstream(dir.file("in.lj")) << "units lj\natom_style atomic\nlattice fcc 0.8442\nregion box block 0 6 0 6 0 6\ncreate_box 2 box\n"
                                        "create_atoms 1 box\nmass * 1.0\nset type 1 type/fraction 2 0.3 12345\n"
                                        "velocity all create 3.0 87287 loop geom\npair_style lj/cut 2.5\npair_coeff * * 1.0 1.0 2.5\n"
                                        "fix 1 all nve\n"
                                        "dump 1 all custom 20 plain.lammpstrj id type x y z vx\n"
                                        "dump 2 all custom/gz 20 run.lammpstrj.gz id type x y z vx\n"
                                        "dump 3 all custom/zstd 20 run.lammpstrj.zst id type x y z vx\n"
                                        "dump 4 all xyz 20 plain.xyz\ndump 5 all xyz/gz 20 run.xyz.gz\nrun 100\n";
    const std::string cmd = "cd " + dir.path().string() + " && OMPI_MCA_plm=isolated OMPI_MCA_btl_vader_single_copy_mechanism=none " GLYPHCAST_LAMMPS_EXE
                            " -log none -screen none -in in.lj";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    auto plain = test::openOrThrow(dir.file("plain.lammpstrj"));
    ASSERT_EQ(plain->frameCount(), 6u);
    for (const char* name : {"run.lammpstrj.gz", "run.lammpstrj.zst"}) {
        auto z = test::openOrThrow(dir.file(name));
        ASSERT_EQ(z->frameCount(), 6u) << name;
        for (std::size_t f = 0; f < 6; ++f) {
            data::LoadOptions o;
            o.keepKeys = true;
            o.colourBy = "vx";
            auto a = data::loadFrame(*z, f, o), b = data::loadFrame(*plain, f, o);
            ASSERT_TRUE(std::holds_alternative<data::ParticleSet>(a)) << name << " " << std::get<data::DataError>(a).what();
            expectSameSet(std::get<data::ParticleSet>(a), std::get<data::ParticleSet>(b));
            EXPECT_EQ(z->frameLabel(f).step, f * 20);
        }
    }
    auto xyzPlain = test::openOrThrow(dir.file("plain.xyz")), xyzGz = test::openOrThrow(dir.file("run.xyz.gz"));
    ASSERT_EQ(xyzGz->frameCount(), 6u);
    expectSameSet(load(*xyzGz, 5, 1, ""), load(*xyzPlain, 5, 1, ""));
}
#endif

} // namespace
} // namespace glyphcast
