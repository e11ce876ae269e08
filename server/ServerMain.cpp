// glyphcast-server: loads data sets, then serves the page, the HTTP API and the frame stream
// on one port (docs/PROTOCOL.md, docs/DEPLOY.md).

#include "server/tools/HugePages.h"
#include "renderer/data/CellGrid.h"
#include "server/net/HttpServer.h"
#include "server/service/RenderService.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>
#include <random>
#include <string>

#ifndef GLYPHCAST_WEB_ROOT
#define GLYPHCAST_WEB_ROOT "web_client"
#endif

namespace {

using namespace glyphcast;
using namespace glyphcast::server;

constexpr const char* kUsage = R"(usage: glyphcast-server [--data [NAME=]SPEC ...] [options]

Serves particle data sets as ray-cast spheres to browsers over WebSocket, and an HTTP API.

  --data [NAME=]SPEC   a data set (repeatable): a file or synthetic:... as glyphcast-render
                       takes it; NAME defaults to the synthetic kind or the file name.
                       Without --data: the built-in 1M-atom crack (synthetic:crack?n=1000000)
  --bind ADDRESS       listen address (default 127.0.0.1; 0.0.0.0 exposes it to the network)
  --port N             TCP port (default 8080; 0 picks a free one)
  --token auto|none|@FILE
                       auto (default): 24 random bytes, printed once in the URL; @FILE: read
                       from FILE; none: no authentication (only behind another guard)
  --allow-origin URL   a browser origin, besides the server's own, allowed to open the
                       WebSocket, e.g. https://viz.example.org (repeatable)
  --web-root DIR       the web client files (default: the source tree's web_client)
  --max-sessions N     concurrent viewers (default 16)
  --still-delay MS     camera still this long before the full-quality frame (default 300)
  --grid N|NxMxK|auto  culling grid (default 15)
  --positions float|16bit
                       how positions are held (default float); 16bit: 16-bit offsets on a
                       lattice per block of 128 particles, 6 B instead of 12 (docs/ACCURACY.md)
  --jobs-dir DIR|none  where movie jobs keep their frames (default
                       $XDG_STATE_HOME/glyphcast/jobs, i.e. ~/.local/state/glyphcast/jobs);
                       none: no /api/jobs. One server per folder.
  --jobs-max-mb N      frames on disk, all jobs (default 2048); the oldest finished jobs go
  --jobs-max N         jobs queued or running at once (default 8); more are answered 503
  --io-threads N       network threads (default 1)
  --egl-device N       EGL device index (default: the first hardware device, else software)
)";

[[noreturn]] void usageError(const std::string& message) {
    std::fprintf(stderr, "glyphcast-server: %s\n(see glyphcast-server --help)\n", message.c_str());
    std::exit(2);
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

DatasetSpec parseDataArg(const std::string& arg) {
    DatasetSpec d;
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
    if (d.name.empty() || d.spec.empty()) usageError("--data needs [NAME=]SPEC, got \"" + arg + "\"");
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

} // namespace

int main(int argc, char** argv) {
    glyphcast::tools::useHugePagesForMalloc(argv);
    ServiceConfig service;
    NetConfig net;
    net.webRoot = GLYPHCAST_WEB_ROOT;
    std::string tokenArg = "auto";
    std::string jobsDir;
    JobConfig jobs;
    std::vector<std::string> args(argv + 1, argv + argc);
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        auto value = [&]() -> const std::string& {
            if (i + 1 >= args.size()) usageError(a + " needs a value");
            return args[++i];
        };
        auto number = [&](long lo, long hi) {
            const std::string& v = value();
            char* end = nullptr;
            const long n = std::strtol(v.c_str(), &end, 10);
            if (v.empty() || *end || n < lo || n > hi) usageError(a + " needs an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
            return n;
        };
        if (a == "--help" || a == "-h") {
            std::fputs(kUsage, stdout);
            return 0;
        } else if (a == "--data") {
            DatasetSpec d = parseDataArg(value());
            for (const DatasetSpec& other : service.datasets)
                if (other.name == d.name) usageError("two data sets are named \"" + d.name + "\"; use NAME=SPEC");
            service.datasets.push_back(std::move(d));
        } else if (a == "--bind") net.bind = value();
        else if (a == "--port") net.port = static_cast<unsigned short>(number(0, 65535));
        else if (a == "--token") tokenArg = value();
        else if (a == "--allow-origin") net.allowOrigins.push_back(value());
        else if (a == "--web-root") net.webRoot = value();
        else if (a == "--max-sessions") service.maxSessions = static_cast<std::size_t>(number(1, 1024));
        else if (a == "--still-delay") service.stillDelay = std::chrono::milliseconds(number(0, 60000));
        else if (a == "--io-threads") net.ioThreads = static_cast<int>(number(1, 64));
        else if (a == "--jobs-dir") jobsDir = value();
        else if (a == "--jobs-max-mb") jobs.maxBytes = static_cast<std::uint64_t>(number(1, 1 << 24)) << 20;
        else if (a == "--jobs-max") jobs.maxActive = static_cast<std::size_t>(number(1, 1024));
        else if (a == "--egl-device") service.eglDevice = static_cast<int>(number(0, 64));
        else if (a == "--grid") {
            const auto g = parseGridSpec(value());
            if (!g) usageError("--grid needs N, NxMxK with 1..1024 cells per axis, or auto");
            service.grid = *g;
        } else if (a == "--positions") {
            const auto p = parsePositionStorage(value());
            if (!p) usageError("--positions must be float or 16bit");
            service.positions = *p;
        } else usageError("unknown option " + a);
    }
    if (service.datasets.empty()) service.datasets.push_back({"crack", "synthetic:crack?n=1000000"});
    if (tokenArg == "auto") net.token = randomToken();
    else if (tokenArg == "none") net.token.reset();
    else if (tokenArg.size() > 1 && tokenArg[0] == '@') {
        std::ifstream in(tokenArg.substr(1));
        std::string token;
        if (!in || !std::getline(in, token)) usageError("cannot read a token from " + tokenArg.substr(1));
        while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
        if (token.size() < 16 || token.size() > 256) usageError("the token in " + tokenArg.substr(1) + " must be 16..256 characters");
        net.token = token;
    } else usageError("--token must be auto, none or @FILE");
    service.log = logLine;
    net.log = logLine;
    jobs.log = logLine;
    if (jobsDir.empty()) {
        const char* state = std::getenv("XDG_STATE_HOME");
        const char* home = std::getenv("HOME");
        if (state && *state) jobsDir = std::string(state) + "/glyphcast/jobs";
        else if (home && *home) jobsDir = std::string(home) + "/.local/state/glyphcast/jobs";
        else jobsDir = "glyphcast-jobs";
    }

    try {
        RenderService renderService(service);
        std::optional<JobManager> jobManager;
        if (jobsDir != "none") {
            jobs.directory = jobsDir;
            jobManager.emplace(renderService, jobs);
            logLine("jobs: frames in " + jobsDir);
        }
        HttpServer server(net, renderService, jobManager ? &*jobManager : nullptr);
        const std::string host = net.bind == "0.0.0.0" ? "127.0.0.1" : net.bind;
        logLine("renderer: " + renderService.rendererName());
        std::printf("glyphcast-server: serving %zu data set%s on %s:%u\n", service.datasets.size(), service.datasets.size() == 1 ? "" : "s",
                    net.bind.c_str(), server.port());
        std::printf("open this URL (it holds the access token; keep it private):\n  http://%s:%u/%s\n", host.c_str(), server.port(),
                    net.token ? ("?token=" + *net.token).c_str() : "");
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
