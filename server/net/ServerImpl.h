#pragma once

// HttpServer's insides, shared by its three Beast translation units: HttpServer.cpp (listening,
// starting and stopping), HttpSession.cpp (HTTP requests and the API) and WsSession.cpp (the
// frame stream). Everything Beast is here and in those three; no other file includes this.

#include "server/net/Access.h"
#include "server/net/HttpServer.h"
#include "server/service/Bookmarks.h"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>

namespace glyphcast::net {

namespace beast = boost::beast;
namespace http = beast::http;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

class WsSession;

struct HttpServer::Impl {
    // Declaration order matters: sessions still in the io_context when it is destroyed
    // unregister themselves, so the registry must outlive `ioc`, and the acceptor must not.
    NetConfig config;
    service::RenderService& service;
    service::JobManager* jobs = nullptr;  // optional: the /api/jobs endpoints answer 404 without it
    service::BookmarkStore bookmarks;
    std::mutex mutex;
    std::map<WsSession*, std::weak_ptr<WsSession>> sockets;
    std::atomic<bool> stopping{false};
    std::atomic<std::size_t> unauthenticated{0};  // HTTP connections that have not authenticated (NetConfig)
    Access access;
    std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
    std::filesystem::path webRoot;  // canonical
    asio::io_context ioc;
    tcp::acceptor acceptor;
    std::optional<asio::signal_set> signals;
    asio::steady_timer acceptRetry{acceptor.get_executor()};  // on the acceptor's strand
    std::atomic<std::uint64_t> acceptErrors{0};
    int acceptFailures = 0;  // in a row; the retry waits 50 ms << it, at most 800 ms
    // API work that may take long (a job's path parsed and sampled) runs here, not on the
    // network threads; last, so it is joined before the rest goes.
    asio::thread_pool apiWork{1};

    Impl(NetConfig c, service::RenderService& s, service::JobManager* j)
        : config(std::move(c)), service(s), jobs(j), bookmarks(config.bookmarksFile, config.log), access(config.token, config.allowOrigins, config.bind), ioc(std::max(1, config.ioThreads)), acceptor(asio::make_strand(ioc)) {}

    void log(const std::string& line) const {
        if (config.log) config.log(line);
    }
    // The token a request carries, and whether it is the server's (Access).
    template <class Request>
    Access::Credential credential(const Request& req) const {
        return access.check(req[http::field::authorization], req.target(), req[http::field::cookie]);
    }
    bool tokenValid(const std::optional<std::string>& presented) const { return access.tokenValid(presented); }

    void registerSocket(WsSession* raw, std::weak_ptr<WsSession> weak) {
        std::lock_guard lock(mutex);
        sockets[raw] = std::move(weak);
    }
    void unregisterSocket(WsSession* raw) {
        std::lock_guard lock(mutex);
        sockets.erase(raw);
    }
    std::size_t closeAll();  // returns how many sockets were asked to close
    void accept();
    void serve();  // runs the io_context on this thread until it stops, through handler exceptions
    void acceptLater(const beast::error_code& ec);  // after a failed accept
};

// Starts serving an accepted connection's HTTP requests (HttpSession.cpp).
void startHttpSession(tcp::socket socket, HttpServer::Impl& server);
// Takes over an upgraded connection as the frame stream (WsSession.cpp); `authenticated`: the
// request carried the token, else the hello must.
void startWebSocket(tcp::socket socket, HttpServer::Impl& server, bool authenticated, http::request<http::string_body> request);
// Closes a frame stream with "going away" (any thread).
void closeGoingAway(const std::shared_ptr<WsSession>& session);

} // namespace glyphcast::net