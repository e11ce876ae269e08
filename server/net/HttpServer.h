#pragma once

#include "server/service/Jobs.h"
#include "server/service/RenderService.h"

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace glyphcast::net {

struct NetConfig {
    std::string bind = "127.0.0.1";
    unsigned short port = 8080;          // 0: any free port (see HttpServer::port())
    std::optional<std::string> token;    // nullopt: no authentication (--token none)
    std::vector<std::string> allowOrigins;  // extra browser origins allowed to open the WebSocket
    std::filesystem::path webRoot;       // the web_client folder
    int ioThreads = 1;
    std::size_t maxBodyBytes = 1 << 20;  // HTTP request bodies (read only once the headers pass)
    // Connections that have not shown the token yet (or its session cookie): at most this many
    // at once (more are closed as they arrive), each with this long to send its headers.
    // Per-address limits would not help: tunnelled viewers all come from 127.0.0.1.
    std::size_t maxUnauthenticated = 64;
    std::chrono::milliseconds requestTimeout{30000};  // to read a request, and (plus 1 ms a KiB) to write its answer
    std::chrono::milliseconds unauthenticatedTimeout{5000};
    // Where /api/bookmarks keeps its bookmarks (empty: in memory only, gone with the server).
    std::filesystem::path bookmarksFile;
    std::function<void(const std::string&)> log;
};

// HTTP and WebSocket on one port (Boost.Beast, in HttpServer.cpp, HttpSession.cpp and
// WsSession.cpp only; this header includes none of it):
// the web_client files, /api/datasets, /api/stats, /healthz, POST /api/render (one still),
// /api/jobs (movie jobs, with a JobManager), and /ws, the frame stream of docs/PROTOCOL.md. Security: a token (query parameter exchanged for a cookie, Authorization
// header, or the hello message), a Host check against DNS rebinding when bound to loopback,
// an Origin check on the WebSocket, bounded message and body sizes, timeouts; an
// unauthenticated socket is sent nothing but a refusal.
//
// Lifetime: stop the RenderService (after run() returns) before destroying the HttpServer; its
// sessions post frames to this server's executor.
class HttpServer {
public:
    // Binds and listens; throws std::runtime_error when it cannot.
    HttpServer(NetConfig config, service::RenderService& service, service::JobManager* jobs = nullptr);
    ~HttpServer();
    HttpServer(const HttpServer&) = delete;
    HttpServer& operator=(const HttpServer&) = delete;

    unsigned short port() const;

    // Serves on the calling thread (and ioThreads - 1 more) until stop() or, with
    // handleSignals, SIGINT/SIGTERM. Returns once every connection is closed (or after a grace
    // period of two seconds).
    void run(bool handleSignals = false);

    // Graceful: stops accepting, closes every WebSocket with "going away". Any thread.
    void stop();

    // Accepts that failed (out of file descriptors, say); after each the acceptor waits, 50 ms
    // doubling to 800 ms, instead of trying again at once.
    std::uint64_t acceptErrors() const;

    struct Impl;  // opaque: the connections in HttpServer.cpp share it

private:
    std::unique_ptr<Impl> impl_;
};

} // namespace glyphcast::net