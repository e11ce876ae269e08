// glyphcast-soak: many clients that view, switch, misbehave and vanish against a live server for
// a set time, with the server's memory and file descriptors sampled throughout. See --help.

#include "server/tools/CommandLine.h"
#include "server/tools/Soak.h"
#include "server/tools/WsUrl.h"

#include <boost/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace json = boost::json;
using namespace glyphcast;
using tools::CommandLine;
using Clock = std::chrono::steady_clock;

constexpr const char* kSynopsis = R"(usage: glyphcast-soak --url ws://HOST:PORT[?token=T] [--pid PID] [options]

Runs N clients against a live server for --duration seconds. Each client lives a random while
(--life) as one role, leaves as that role does and comes back as another: viewers that orbit and
acknowledge every frame, switchers that also change data set and timestep, clients that send
bad messages (each must be answered with its error, or, past the size limit, a close), slow
readers, clients that never read, clients that go silent, and clients that reset the connection
without closing. With --pid it samples the server's resident memory, open file descriptors and
threads every --sample seconds and calls it a crash if the process goes away.

It reports expected outcomes (errors that answer bad messages, "server full" refusals) apart
from unexpected ones (an error for a good message, a hang-up on a client that broke no rule, a
moving viewer without a frame for 30 s, a malformed frame), and exits 1 on a crash, an
unexpected outcome, file descriptors not back to their start --drain seconds after the clients
left, or resident memory grown by --max-growth or more over the second half of the run.)";

struct ProcessSample {
    bool alive = false;
    double rssMb = 0;
    int fds = 0, threads = 0;
};

// /proc/PID: VmRSS and Threads from status, the entries of fd/.
ProcessSample sampleProcess(int pid) {
    ProcessSample s;
    if (pid <= 0) return s;
    const std::string dir = "/proc/" + std::to_string(pid);
    std::ifstream status(dir + "/status");
    if (!status) return s;
    for (std::string line; std::getline(status, line);) {
        if (line.rfind("VmRSS:", 0) == 0) s.rssMb = std::stod(line.substr(6)) / 1024.0;
        if (line.rfind("Threads:", 0) == 0) s.threads = std::stoi(line.substr(8));
        if (line.rfind("State:", 0) == 0 && line.find('Z') != std::string::npos) return s;  // a zombie has exited
    }
    std::error_code ec;
    for (auto it = std::filesystem::directory_iterator(dir + "/fd", ec); !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) ++s.fds;
    s.alive = !ec;
    return s;
}

struct Row {
    double t;
    ProcessSample process;
    std::uint64_t connected, lives, frames, bytes, unexpected;
};

} // namespace

int main(int argc, char** argv) {
    CommandLine cl("glyphcast-soak", kSynopsis);
    cl.add()("url", CommandLine::value("URL"), "ws://HOST:PORT[/ws][?token=T] (the URL glyphcast-server prints works too)")
        ("token", CommandLine::value("T"), "the access token (or in the URL)")
        ("pid", CommandLine::value("PID"), "the server's process, to sample and to watch for a crash (same machine)")
        ("clients", CommandLine::value("N"), "clients at once (default 64)")
        ("duration", CommandLine::value("S"), "seconds (default 600)")
        ("sample", CommandLine::value("S"), "seconds between samples (default 10)")
        ("life", CommandLine::value("MIN-MAX"), "seconds a client stays before it leaves and comes back as another (default 3-20)")
        ("size", CommandLine::value("WxH"), "viewport in device pixels (default 640x480)")
        ("drain", CommandLine::value("S"), "after the clients left, seconds to wait for the file descriptors to return to their start (default 30)")
        ("max-growth", CommandLine::value("PERCENT"), "resident memory growth over the second half that fails the soak (default 10)")
        ("seed", CommandLine::value("N"), "random seed (default 1)")
        ("json", CommandLine::value("FILE"), "also write the samples and the outcome as JSON");
    cl.parse(argc, argv);

    tools::SoakOptions o;
    const std::optional<std::string> url = cl.get("url");
    if (!url) cl.fail("--url is required");
    std::string error;
    const std::optional<tools::WsUrl> parts = tools::parseWsUrl(*url, error);
    if (!parts) cl.fail(error);
    o.host = parts->host;
    o.port = parts->port;
    o.target = parts->target;
    o.token = cl.get("token", parts->token);
    const int pid = static_cast<int>(cl.integer("pid", 1, 1 << 30, 0));
    o.clients = static_cast<int>(cl.integer("clients", 1, 4096, o.clients));
    const double duration = cl.number("duration", 1, 7 * 86400, 600);
    const double sampleEvery = cl.number("sample", 0.1, 3600, 10);
    const double drain = cl.number("drain", 0, 3600, 30);
    const double maxGrowth = cl.number("max-growth", 0, 1000, 10);
    o.seed = static_cast<unsigned>(cl.integer("seed", 0, 1L << 31, o.seed));
    cl.size("size", 8192, o.width, o.height);
    if (auto life = cl.get("life")) {
        const std::size_t dash = life->find('-');
        try {
            o.minLife = std::stod(life->substr(0, dash));
            o.maxLife = dash == std::string::npos ? o.minLife : std::stod(life->substr(dash + 1));
        } catch (const std::exception&) {
            cl.fail("--life needs MIN-MAX seconds, got " + *life);
        }
        if (!(o.minLife > 0 && o.maxLife >= o.minLife && o.maxLife < 86400)) cl.fail("--life needs 0 < MIN <= MAX seconds, got " + *life);
    }
    const std::string jsonFile = cl.get("json", "");
    if (pid && !sampleProcess(pid).alive) cl.fail("--pid " + std::to_string(pid) + ": no such process here");

    std::printf("glyphcast-soak: %d clients on %s:%s for %.0f s (lives of %g-%g s, %dx%d)%s\n", o.clients, o.host.c_str(), o.port.c_str(), duration,
                o.minLife, o.maxLife, o.width, o.height, pid ? (", server pid " + std::to_string(pid)).c_str() : "");
    std::printf("%7s %9s %7s %9s %7s %8s %6s %7s %10s\n", "t s", "connected", "lives", "frames", "MB/s", "RSS MB", "fds", "threads", "unexpected");
    tools::SoakTally tally;
    std::vector<Row> rows;
    const ProcessSample before = sampleProcess(pid);
    const auto start = Clock::now();
    auto nextSample = start;
    bool crashed = false;
    std::uint64_t lastBytes = 0;
    auto sample = [&] {
        const double t = std::chrono::duration<double>(Clock::now() - start).count();
        Row r{t, sampleProcess(pid), tally.connected, 0, tally.frames, tally.bytes, tally.unexpectedTotal()};
        for (const auto& l : tally.lives) r.lives += l;
        const double span = rows.empty() ? t : t - rows.back().t;
        std::printf("%7.0f %9llu %7llu %9llu %7.2f %8.1f %6d %7d %10llu\n", t, static_cast<unsigned long long>(r.connected), static_cast<unsigned long long>(r.lives),
                    static_cast<unsigned long long>(r.frames), span > 0 ? static_cast<double>(r.bytes - lastBytes) / span / 1e6 : 0.0, r.process.rssMb,
                    r.process.fds, r.process.threads, static_cast<unsigned long long>(r.unexpected));
        std::fflush(stdout);
        lastBytes = r.bytes;
        if (pid && !r.process.alive) crashed = true;
        rows.push_back(r);
    };
    tools::runSoak(o, tally, [&] {
        const auto now = Clock::now();
        if (now >= nextSample) {
            sample();
            nextSample += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(sampleEvery));
        }
        return crashed || now - start >= std::chrono::duration<double>(duration);
    });
    sample();
    const Row last = rows.back();  // the clients have left
    const Row& atEnd = rows.size() > 1 ? rows[rows.size() - 2] : last;  // the last sample with clients
    // fds back to where they started: the server closes a dropped socket when it notices.
    ProcessSample after = last.process;
    const auto drainEnd = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(drain));
    while (pid && after.alive && after.fds > before.fds && Clock::now() < drainEnd) {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        after = sampleProcess(pid);
    }
    if (pid && !after.alive) crashed = true;

    // Memory over the second half: from the sample nearest half-way to the last one with clients.
    const Row* mid = &rows.front();
    for (const Row& r : rows)
        if (std::abs(r.t - duration / 2) < std::abs(mid->t - duration / 2)) mid = &r;
    double peakLate = 0;
    for (const Row& r : rows)
        if (r.t >= mid->t && &r != &rows.back()) peakLate = std::max(peakLate, r.process.rssMb);
    const double growth = mid->process.rssMb > 0 ? 100.0 * (atEnd.process.rssMb - mid->process.rssMb) / mid->process.rssMb : 0;
    int peakFds = 0;
    for (const Row& r : rows) peakFds = std::max(peakFds, r.process.fds);

    std::printf("\nclients' lives by role:");
    for (int i = 0; i < tools::kSoakRoles; ++i)
        std::printf("%s %s %llu", i ? "," : "", tools::soakRoleName(static_cast<tools::SoakRole>(i)), static_cast<unsigned long long>(tally.lives[i].load()));
    std::printf("\nframes received: %llu (%.1f MB)\n", static_cast<unsigned long long>(tally.frames.load()), static_cast<double>(tally.bytes.load()) / 1e6);
    std::printf("expected outcomes:\n");
    for (const auto& [kind, n] : tally.expectedKinds()) std::printf("  %8llu  %s\n", static_cast<unsigned long long>(n), kind.c_str());
    std::printf("unexpected outcomes: %llu\n", static_cast<unsigned long long>(tally.unexpectedTotal()));
    for (const auto& [kind, n] : tally.unexpectedKinds()) std::printf("  %8llu  %s\n", static_cast<unsigned long long>(n), kind.c_str());
    if (!tally.firstUnexpected().empty()) std::printf("  first: %s\n", tally.firstUnexpected().c_str());
    bool fdsBack = true, grewTooMuch = false;
    if (pid) {
        fdsBack = after.alive && after.fds <= before.fds;
        grewTooMuch = growth >= maxGrowth;
        std::printf("server: %s\n", crashed ? "CRASHED (the process went away)" : "no crash");
        std::printf("resident memory: %.1f MB before, %.1f MB at %.0f s, %.1f MB at %.0f s (%+.1f%% over the second half; peak there %.1f MB), "
                    "%.1f MB after the clients left\n",
                    before.rssMb, mid->process.rssMb, mid->t, atEnd.process.rssMb, atEnd.t, growth, peakLate, after.rssMb);
        std::printf("file descriptors: %d before, peak %d, %d after the clients left (%s)\n", before.fds, peakFds, after.fds,
                    fdsBack ? "back to the start" : "NOT back to the start");
    }

    if (!jsonFile.empty()) {
        json::array samples;
        for (const Row& r : rows)
            samples.push_back(json::object{{"t", r.t}, {"rss_mb", r.process.rssMb}, {"fds", r.process.fds}, {"threads", r.process.threads},
                                           {"connected", r.connected}, {"lives", r.lives}, {"frames", r.frames}, {"unexpected", r.unexpected}});
        json::object expected, unexpected, lives;
        for (const auto& [kind, n] : tally.expectedKinds()) expected[kind] = n;
        for (const auto& [kind, n] : tally.unexpectedKinds()) unexpected[kind] = n;
        for (int i = 0; i < tools::kSoakRoles; ++i) lives[tools::soakRoleName(static_cast<tools::SoakRole>(i))] = tally.lives[i].load();
        const json::object out{{"url", *url},
                               {"clients", o.clients},
                               {"duration_s", duration},
                               {"crashed", crashed},
                               {"rss_mb", json::object{{"before", before.rssMb}, {"mid", mid->process.rssMb}, {"end", atEnd.process.rssMb}, {"after", after.rssMb}}},
                               {"rss_growth_second_half_percent", growth},
                               {"fds", json::object{{"before", before.fds}, {"peak", peakFds}, {"after", after.fds}}},
                               {"lives", std::move(lives)},
                               {"frames", tally.frames.load()},
                               {"expected", std::move(expected)},
                               {"unexpected", std::move(unexpected)},
                               {"samples", std::move(samples)}};
        std::ofstream f(jsonFile);
        f << json::serialize(out) << '\n';
        if (!f) {
            std::fprintf(stderr, "glyphcast-soak: cannot write %s\n", jsonFile.c_str());
            return 1;
        }
    }
    return crashed || tally.unexpectedTotal() > 0 || !fdsBack || grewTooMuch ? 1 : 0;
}
