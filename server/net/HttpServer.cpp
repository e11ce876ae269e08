// HttpServer: listening, and starting and stopping the connections (HttpSession.cpp,
// WsSession.cpp).

#include "server/net/ServerImpl.h"

#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>

#include <thread>
#include <vector>

namespace glyphcast::net {

using namespace std::chrono_literals;

void HttpServer::Impl::accept() {
    acceptor.async_accept(asio::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
        if (ec) return acceptLater(ec);
        acceptFailures = 0;
        beast::error_code ignored;
        if (unauthenticated.load() >= config.maxUnauthenticated) {
            socket.close(ignored);  // full of strangers: they time out within unauthenticatedTimeout
        } else {
            socket.set_option(tcp::no_delay(true), ignored);  // Nagle off: 40 ms -> 1.4 ms per frame (measured on loopback)
            startHttpSession(std::move(socket), *this);
        }
        accept();
    });
}

void HttpServer::Impl::acceptLater(const beast::error_code& ec) {
    if (!acceptor.is_open() || stopping || ec == asio::error::operation_aborted) return;
    // Out of file descriptors (EMFILE) the connection stays in the backlog and the next accept
    // fails at once: trying again at once would spin a core. Wait, longer each time.
    if (acceptErrors++ == 0 || acceptFailures == 4) log("accept failed: " + ec.message() + " (waiting before the next)");
    acceptRetry.expires_after(std::chrono::milliseconds(50) * (1 << std::min(acceptFailures, 4)));
    ++acceptFailures;
    acceptRetry.async_wait([this](beast::error_code waited) {
        if (!waited && acceptor.is_open() && !stopping) accept();
    });
}

void HttpServer::Impl::serve() {
    // A handler that throws would end run() on its thread, and the server would unwind while
    // the render thread still posts frames to its sockets: the connection that threw is
    // dropped, the server logs it and goes on serving everyone else.
    for (;;) {
        try {
            ioc.run();
            return;
        } catch (const std::exception& e) {
            log(std::string("network handler failed: ") + e.what());
        } catch (...) {
            log("network handler failed");
        }
    }
}

std::size_t HttpServer::Impl::closeAll() {
    std::vector<std::shared_ptr<WsSession>> live;
    {
        std::lock_guard lock(mutex);
        for (auto& [raw, weak] : sockets)
            if (auto s = weak.lock()) live.push_back(std::move(s));
    }
    for (auto& s : live) closeGoingAway(s);
    return live.size();
}

HttpServer::HttpServer(NetConfig config, service::RenderService& service, service::JobManager* jobs) : impl_(std::make_unique<Impl>(std::move(config), service, jobs)) {
    Impl& m = *impl_;
    std::error_code fsError;
    m.webRoot = std::filesystem::canonical(m.config.webRoot, fsError);
    if (fsError) throw std::runtime_error("web client folder " + m.config.webRoot.string() + ": " + fsError.message());
    beast::error_code ec;
    const auto address = asio::ip::make_address(m.config.bind == "localhost" ? "127.0.0.1" : m.config.bind, ec);
    if (ec) throw std::runtime_error("--bind " + m.config.bind + ": not an IP address");
    const tcp::endpoint endpoint(address, m.config.port);
    m.acceptor.open(endpoint.protocol(), ec);
    if (!ec) m.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
    if (!ec) m.acceptor.bind(endpoint, ec);
    if (!ec) m.acceptor.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) throw std::runtime_error("cannot listen on " + m.config.bind + ":" + std::to_string(m.config.port) + ": " + ec.message());
    m.access.setCookieName("glyphcast_token_" + std::to_string(m.acceptor.local_endpoint().port()));
    m.accept();
}

HttpServer::~HttpServer() {
    stop();
    impl_->ioc.stop();
}

unsigned short HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

std::uint64_t HttpServer::acceptErrors() const { return impl_->acceptErrors.load(); }

void HttpServer::run(bool handleSignals) {
    Impl& m = *impl_;
    if (handleSignals) {
        m.signals.emplace(m.ioc, SIGINT, SIGTERM);
        m.signals->async_wait([this](beast::error_code ec, int signal) {
            if (ec) return;
            impl_->log(std::string("received ") + (signal == SIGINT ? "SIGINT" : "SIGTERM") + ", shutting down");
            stop();
        });
    }
    std::vector<std::thread> extra;
    for (int i = 1; i < m.config.ioThreads; ++i) extra.emplace_back([&m] { m.serve(); });
    m.serve();
    for (auto& t : extra) t.join();
}

void HttpServer::stop() {
    Impl& m = *impl_;
    if (m.stopping.exchange(true)) return;
    // On the acceptor's strand: with --io-threads > 1 an accept may be completing on another
    // thread, and an acceptor is not safe to use from two at once.
    asio::post(m.acceptor.get_executor(), [&m] {
        beast::error_code ec;
        m.acceptor.close(ec);
        m.acceptRetry.cancel();
        if (m.signals) m.signals->cancel(ec);
        const std::size_t closing = m.closeAll();
        // Sockets that do not finish their close handshake in time are cut off.
        auto timer = std::make_shared<asio::steady_timer>(m.ioc, closing ? 2000ms : 50ms);
        timer->async_wait([&m, timer](beast::error_code) { m.ioc.stop(); });
    });
}

} // namespace glyphcast::net