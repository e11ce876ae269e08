// glyphcast-server: loads data sets, then serves the page, the HTTP API and the frame stream
// on one port (docs/PROTOCOL.md, docs/DEPLOY.md).

#include "server/tools/CommandLine.h"
#include "server/tools/HugePages.h"
#include "server/tools/ServerBanner.h"
#include "renderer/data/CellGrid.h"
#include "server/net/HttpServer.h"
#include "server/service/RenderService.h"
#include "renderer/dist/Launch.h"
#ifdef GLYPHCAST_HAVE_MPI
#include "server/ranks/RankServer.h"
#include "server/ranks/ShareLoads.h"
#endif

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <malloc.h>
#include <iostream>
#include <mutex>
#include <random>
#include <string>

#ifndef GLYPHCAST_WEB_ROOT
#define GLYPHCAST_WEB_ROOT "web_client"
#endif

namespace {

using namespace glyphcast;
using glyphcast::tools::CommandLine;

constexpr const char* kSynopsis = R"(usage: glyphcast-server [--data [NAME=]SPEC ...] [options]

Serves particle data sets as ray-cast spheres to browsers over WebSocket, and an HTTP API.)";

// The options, as --help lists them.
CommandLine commandLine() {
    CommandLine cl("glyphcast-server", kSynopsis);
    cl.add()("data", CommandLine::value("[NAME=]SPEC"),
             "a data set (repeatable): a file, a file a timestep ('dump.*.lammpstrj', quoted) or synthetic:... as glyphcast-render takes "
             "it; NAME defaults to the synthetic kind or the file name. Without --data: the built-in 1M-atom crack "
             "(synthetic:crack?n=1000000)")
        ("bind", CommandLine::value("ADDRESS"), "listen address (default 127.0.0.1; 0.0.0.0 exposes it to the network)")
        ("port", CommandLine::value("N"), "TCP port (default 8080; 0 picks a free one)")
        ("token", CommandLine::value("auto|none|@FILE"),
         "auto (default): 24 random bytes, printed once in the URL; @FILE: read from FILE; none: no authentication (only behind another "
         "guard)")
        ("allow-origin", CommandLine::value("URL"),
         "a browser origin, besides the server's own, allowed to open the WebSocket, e.g. https://viz.example.org (repeatable)")
        ("web-root", CommandLine::value("DIR"), "the web client files (default: the source tree's web_client)")
        ("max-sessions", CommandLine::value("N"), "concurrent viewers (default 16)")
        ("still-delay", CommandLine::value("MS"), "camera still this long before the full-quality frame (default 300)")
        ("renderer", CommandLine::value("auto|gl|cpu"),
         "the engine (default auto: cpu where the EGL device is a software rasteriser such as llvmpipe, gl on a GPU); the picture is the same "
         "(docs/RENDERING.md, \"The CPU renderer\")")
        ("cpu-threads", CommandLine::value("N"), "threads the CPU renderer casts rays on (default 0: every core; the loaders run beside them)")
        ("grid", CommandLine::value("N|NxMxK|auto"), "culling grid (default 15)")
        ("positions", CommandLine::value("float|16bit"),
         "how positions are held (default float); 16bit: 16-bit offsets on a lattice per block of 128 particles, 6 B instead of 12 "
         "(docs/ACCURACY.md)")
        ("bookmarks", CommandLine::value("FILE|none"),
         "where /api/bookmarks keeps the named views (default: bookmarks.json beside the jobs folder; none: in memory only)")
        ("jobs-dir", CommandLine::value("DIR|none"),
         "where movie jobs keep their frames (default $XDG_STATE_HOME/glyphcast/jobs, i.e. ~/.local/state/glyphcast/jobs); none: no "
         "/api/jobs. One server per folder.")
        ("jobs-max-mb", CommandLine::value("N"), "frames on disk, all jobs (default 2048); the oldest finished jobs go")
        ("jobs-max", CommandLine::value("N"), "jobs queued or running at once (default 8); more are answered 503")
        ("cache-mb", CommandLine::value("N"),
         "memory for timesteps held at once, host and GPU (default: a quarter of the machine's memory, and at least the first timesteps "
         "plus three)")
        ("timestep-grid", CommandLine::value("keep|sort"),
         "keep (default): a trajectory's timestep is gathered into the order of one loaded beside it (same ids) and only its boxes "
         "recomputed, sorted again when they loosen; sort: every timestep sorted into its grid afresh (docs/DATA.md)")
        ("loaders", CommandLine::value("N"), "threads loading timesteps beside rendering (default 2; each parses and grids on every core)")
        ("poll-ms", CommandLine::value("MS"), "how often growing trajectories are looked at for new timesteps (default 1000; 0: never)")
        ("io-threads", CommandLine::value("N"), "network threads (default 1)")
        ("egl-device", CommandLine::value("N"), "EGL device index (default: the first hardware device, else software)")
        ("shared-occluders", CommandLine::flag(),
         "under mpirun: the ranks share a coarse depth image of their pre-pass and cull what the others hide (default: plain sort-last; "
         "docs/DISTRIBUTED.md); the image is the same");
    return cl;
}

std::string randomToken() {
    std::random_device device;  // /dev/urandom on Linux
    static const char* hex = "0123456789abcdef";
    std::string token;
    for (int i = 0; i < 24; ++i) {
        const unsigned byte = device() & 0xffu;
        token.push_back(hex[byte >> 4]);
        token.push_back(hex[byte & 15]);
    }
    return token;
}

service::DatasetSpec parseDataArg(const CommandLine& cl, const std::string& arg) {
    service::DatasetSpec d;
    const std::size_t eq = arg.find('=');
    const std::size_t special = arg.find_first_of(":?/.");
    if (eq != std::string::npos && eq > 0 && (special == std::string::npos || eq < special)) {
        d.name = arg.substr(0, eq);
        d.spec = arg.substr(eq + 1);
    } else {
        d.spec = arg;
        std::string base = arg.substr(0, arg.find('?'));
        if (base.rfind("synthetic:", 0) == 0) d.name = base.substr(10);
        else {
            const std::size_t slash = base.find_last_of('/');
            if (slash != std::string::npos) base = base.substr(slash + 1);
            d.name = base.substr(0, base.find('.'));
        }
    }
    if (d.name.empty() || d.spec.empty()) cl.fail("--data needs [NAME=]SPEC, got \"" + arg + "\"");
    return d;
}

void logLine(const std::string& line) {
    static std::mutex mutex;
    std::lock_guard lock(mutex);
    const std::time_t now = std::time(nullptr);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%H:%M:%S", std::localtime(&now));
    std::fprintf(stderr, "%s %s\n", stamp, line.c_str());
}

// The access token --token names (none: no authentication).
std::optional<std::string> readToken(const CommandLine& cl, const std::string& tokenArg) {
    if (tokenArg == "auto") return randomToken();
    if (tokenArg == "none") return std::nullopt;
    if (tokenArg.size() > 1 && tokenArg[0] == '@') {
        std::ifstream in(tokenArg.substr(1));
        std::string token;
        if (!in || !std::getline(in, token)) cl.fail("cannot read a token from " + tokenArg.substr(1));
        while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
        if (token.size() < 16 || token.size() > 256) cl.fail("the token in " + tokenArg.substr(1) + " must be 16..256 characters");
        return token;
    }
    cl.fail("--token must be auto, none or @FILE");
}

// The default folder of movie jobs: $XDG_STATE_HOME/glyphcast/jobs, else ~/.local/state/glyphcast/jobs.
std::string defaultJobsDir() {
    const char* state = std::getenv("XDG_STATE_HOME");
    const char* home = std::getenv("HOME");
    if (state && *state) return std::string(state) + "/glyphcast/jobs";
    if (home && *home) return std::string(home) + "/.local/state/glyphcast/jobs";
    return "glyphcast-jobs";
}

} // namespace

int main(int argc, char** argv) {
    glyphcast::tools::useHugePagesForMalloc(argv);
    // Every allocation of 1 MiB or more its own mapping, given back when freed. glibc's default
    // threshold rises to the size of each large block freed, so after the first viewer leaves its
    // view history's buffers (llvmpipe's "GPU" memory, megabytes each) come from the heap, and
    // viewers that come and go leave the heap fragmented: 64 of them for 30 s left the server at
    // 744 MB after they had gone, 285 MB with this (docs/BENCHMARKS.md, "The fault soak").
    mallopt(M_MMAP_THRESHOLD, 1 << 20);
#ifdef GLYPHCAST_HAVE_MPI
    // Under mpirun: rank 0 serves and draws through every rank; the others draw its orders.
    std::optional<dist::Ranks> ranks;
    // Multiple: the ranks' load threads (ranks::ShareLoads) call MPI beside the render thread.
    if (dist::launchedByMpi()) ranks.emplace(argc, argv, MPI_THREAD_MULTIPLE);
#else
    if (const int refused = dist::refuseRanksWithoutMpi("glyphcast-server")) return refused;
#endif
    CommandLine cl = commandLine();
    cl.parse(argc, argv);
    service::ServiceConfig service;
    net::NetConfig net;
    service::JobConfig jobs;
    for (const std::string& arg : cl.all("data")) {
        service::DatasetSpec d = parseDataArg(cl, arg);
        for (const service::DatasetSpec& other : service.datasets)
            if (other.name == d.name) cl.fail("two data sets are named \"" + d.name + "\"; use NAME=SPEC");
        service.datasets.push_back(std::move(d));
    }
    if (service.datasets.empty()) service.datasets.push_back({"crack", "synthetic:crack?n=1000000"});
    net.bind = cl.get("bind", net.bind);
    net.port = static_cast<unsigned short>(cl.integer("port", 0, 65535, net.port));
    net.allowOrigins = cl.all("allow-origin");
    net.webRoot = cl.get("web-root", GLYPHCAST_WEB_ROOT);
    service.maxSessions = static_cast<std::size_t>(cl.integer("max-sessions", 1, 1024, static_cast<long>(service.maxSessions)));
    service.stillDelay = std::chrono::milliseconds(cl.integer("still-delay", 0, 60000, static_cast<long>(service.stillDelay.count())));
    net.ioThreads = static_cast<int>(cl.integer("io-threads", 1, 64, net.ioThreads));
    if (cl.has("cache-mb")) service.cacheBytes = static_cast<std::uint64_t>(cl.integer("cache-mb", 1, 1 << 30, 0)) << 20;
    service.loaders = static_cast<unsigned>(cl.integer("loaders", 1, 64, static_cast<long>(service.loaders)));
    service.poll = std::chrono::milliseconds(cl.integer("poll-ms", 0, 3600000, static_cast<long>(service.poll.count())));
    if (cl.has("jobs-max-mb")) jobs.maxBytes = static_cast<std::uint64_t>(cl.integer("jobs-max-mb", 1, 1 << 24, 0)) << 20;
    jobs.maxActive = static_cast<std::size_t>(cl.integer("jobs-max", 1, 1024, static_cast<long>(jobs.maxActive)));
    service.eglDevice = static_cast<int>(cl.integer("egl-device", 0, 64, service.eglDevice));
    service.grid = cl.choice("grid", data::parseGridSpec, service.grid, "--grid needs N, NxMxK with 1..1024 cells per axis, or auto");
    service.positions = cl.choice("positions", data::parsePositionStorage, service.positions, "--positions must be float or 16bit");
    service.renderer = cl.choice("renderer", protocol::parseRendererKind, protocol::RendererKind::Auto, "--renderer must be auto, gl or cpu");
    service.cpuThreads = static_cast<unsigned>(cl.integer("cpu-threads", 0, 256, 0));
    const std::string timestepGrid = cl.get("timestep-grid", "keep");
    if (timestepGrid != "keep" && timestepGrid != "sort") cl.fail("--timestep-grid must be keep or sort");
    service.keepLayouts = timestepGrid == "keep";
    const std::string tokenArg = cl.get("token", "auto");
    net.token = readToken(cl, tokenArg);
    const std::string jobsDir = cl.get("jobs-dir").value_or(defaultJobsDir());
    const std::string bookmarks = cl.get("bookmarks").value_or(jobsDir == "none" ? "none" : (std::filesystem::path(jobsDir).parent_path() / "bookmarks.json").string());
    if (bookmarks != "none") net.bookmarksFile = bookmarks;
    service.log = logLine;
    net.log = logLine;
    jobs.log = logLine;

#ifdef GLYPHCAST_HAVE_MPI
    std::shared_ptr<ranks::RankLink> link;
    std::unique_ptr<ranks::ShareLoads> loads;
    if (ranks) {
        // The server's ranks draw with the GL path: its CPU renderer on ranks is not built yet
        // (glyphcast-render's is, docs/DISTRIBUTED.md).
        if (service.renderer == protocol::RendererKind::Cpu) cl.fail("--renderer cpu does not run on the server's MPI ranks yet: leave it out (or auto) there");
        service.renderer = protocol::RendererKind::Gl;
        // Each rank reads its share of every timestep where MPI lets threads call it at once;
        // else each reads every timestep whole and keeps its region.
        if (ranks->threadLevel() >= MPI_THREAD_MULTIPLE) loads = std::make_unique<ranks::ShareLoads>(*ranks, logLine);
        else if (ranks->rank() == 0) logLine("ranks: this MPI has no MPI_THREAD_MULTIPLE: every rank reads each timestep whole");
        ranks::configureForRanks(service, *ranks, loads.get());
        const bool sharedOccluders = cl.has("shared-occluders");
        if (ranks->rank() != 0) return ranks::runRankWorker(service, *ranks, sharedOccluders);
        link = std::make_shared<ranks::RankLink>(*ranks, sharedOccluders);
        service.draw = link;
        logLine("ranks: " + std::to_string(ranks->size()) + ", each drawing its region of every data set" +
                (loads ? " and reading its share of each timestep" : "") + "; IceT composites onto this one" +
                (sharedOccluders ? "; the ranks share their occluders" : ""));
    }
    // The other ranks end when rank 0 does, however it ends.
    struct StopRanks {
        std::shared_ptr<ranks::RankLink>& link;
        std::unique_ptr<ranks::ShareLoads>& loads;
        ~StopRanks() {
            if (link) link->stop();
            if (loads) loads->stop();
        }
    } stopRanks{link, loads};
#endif
    try {
        service::RenderService renderService(service);
        std::optional<service::JobManager> jobManager;
        if (jobsDir != "none") {
            jobs.directory = jobsDir;
            jobManager.emplace(renderService, jobs);
            logLine("jobs: frames in " + jobsDir);
        }
        net::HttpServer server(net, renderService, jobManager ? &*jobManager : nullptr);
        const std::string host = net.bind == "0.0.0.0" ? "127.0.0.1" : net.bind;
        logLine("renderer: " + renderService.rendererName());
        std::printf("glyphcast-server: serving %zu data set%s on %s:%u\n", service.datasets.size(), service.datasets.size() == 1 ? "" : "s",
                    net.bind.c_str(), server.port());
        std::fputs(tools::openBanner(host, server.port(), tokenArg, net.token).c_str(), stdout);
        std::fflush(stdout);
        server.run(true);
        renderService.stop();
        logLine("stopped");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "glyphcast-server: %s\n", e.what());
        return 1;
    }
    return 0;
}
