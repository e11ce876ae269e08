// The frame stream of one viewer (docs/PROTOCOL.md): the hello, then messages to the render
// service, and its frames and text back, latest frame wins.

#include "server/net/ServerImpl.h"

#include "protocol/Messages.h"

#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/websocket.hpp>

#include <deque>

namespace glyphcast::net {
namespace {

namespace websocket = beast::websocket;
using namespace std::chrono_literals;

constexpr std::size_t kMaxTextQueue = 64;  // queued JSON messages per socket before the oldest go
constexpr auto kHelloTimeout = 10s;        // an unauthenticated socket must say hello by then

} // namespace

class WsSession : public std::enable_shared_from_this<WsSession> {
public:
    WsSession(tcp::socket socket, HttpServer::Impl& server, bool authenticated)
        : ws_(std::move(socket)), server_(server), authenticated_(authenticated), helloTimer_(ws_.get_executor()) {}

    ~WsSession() {
        if (session_) server_.service.closeSession(*session_);
        server_.unregisterSocket(this);
    }

    void run(http::request<http::string_body> req) {
        beast::get_lowest_layer(ws_).expires_never();  // the WebSocket has its own timeouts
        ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
        ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) { res.set(http::field::server, "glyphcast"); }));
        ws_.read_message_max(protocol::kMaxClientMessageBytes);
        ws_.auto_fragment(false);
        ws_.async_accept(req, beast::bind_front_handler(&WsSession::onAccept, shared_from_this()));
    }

    // Any thread.
    void closeGoingAway() {
        asio::post(ws_.get_executor(), [self = shared_from_this()] { self->close(websocket::close_code::going_away, "server shutting down"); });
    }

private:
    void onAccept(beast::error_code ec) {
        if (ec) return;
        server_.registerSocket(this, weak_from_this());
        if (server_.stopping) {
            close(websocket::close_code::going_away, "server shutting down");
            return;
        }
        if (authenticated_) start();
        else {
            helloTimer_.expires_after(kHelloTimeout);
            helloTimer_.async_wait([weak = weak_from_this()](beast::error_code e) {
                if (auto self = weak.lock(); self && !e && !self->authenticated_) self->close(websocket::close_code::policy_error, "unauthorized");
            });
        }
        read();
    }

    void start() {
        auto executor = ws_.get_executor();
        std::weak_ptr<WsSession> weak = weak_from_this();
        auto frames = [weak, executor](std::shared_ptr<const std::string> m) {
            asio::post(executor, [weak, m = std::move(m)]() mutable {
                if (auto self = weak.lock()) self->queueFrame(std::move(m));
            });
        };
        auto text = [weak, executor](std::string m) {
            asio::post(executor, [weak, m = std::move(m)]() mutable {
                if (auto self = weak.lock()) self->queueText(std::move(m));
            });
        };
        session_ = server_.service.openSession(std::move(frames), std::move(text));
        if (!session_) {
            queueText(protocol::toJson(protocol::Error{protocol::ErrorCode::Unavailable, "the server is full or shutting down"}));
            close(websocket::close_code::try_again_later, "server full");
            return;
        }
        queueText(protocol::toJson(server_.service.welcome(*session_)));
    }

    void read() { ws_.async_read(buffer_, beast::bind_front_handler(&WsSession::onRead, shared_from_this())); }

    void onRead(beast::error_code ec, std::size_t) {
        if (ec) return;  // closed, timed out or broken: the destructor cleans up
        if (!ws_.got_text()) {
            buffer_.consume(buffer_.size());
            if (!authenticated_) return close(websocket::close_code::policy_error, "unauthorized");
            queueText(protocol::toJson(protocol::Error{protocol::ErrorCode::BadMessage, "binary messages are not accepted"}));
            return read();
        }
        const std::string text = beast::buffers_to_string(buffer_.data());
        buffer_.consume(buffer_.size());
        protocol::ParseResult parsed = protocol::parseClientMessage(text, server_.service.config().limits);
        if (auto* error = std::get_if<protocol::Error>(&parsed)) {
            if (!authenticated_) return close(websocket::close_code::policy_error, "unauthorized");
            queueText(protocol::toJson(*error));
            return read();
        }
        const protocol::ClientMessage& message = std::get<protocol::ClientMessage>(parsed);
        if (const auto* hello = std::get_if<protocol::Hello>(&message)) {
            if (!authenticated_) {
                if (!server_.tokenValid(hello->token)) return close(websocket::close_code::policy_error, "unauthorized");
                authenticated_ = true;
                helloTimer_.cancel();
                start();
            }
            // What the client decodes, whether its hello came before the welcome (a token) or
            // after it (a cookie): as a settings message's codecs.
            if (session_ && !hello->codecs.empty()) {
                protocol::Settings codecs;
                codecs.codecs = hello->codecs;
                if (auto error = server_.service.apply(*session_, codecs)) queueText(protocol::toJson(*error));
            }
            return read();
        }
        if (!authenticated_) return close(websocket::close_code::policy_error, "unauthorized");
        if (const auto* ping = std::get_if<protocol::Ping>(&message)) queueText(protocol::pongJson(ping->time));
        else if (session_) {
            if (auto error = server_.service.apply(*session_, message)) queueText(protocol::toJson(*error));
        }
        read();
    }

    void queueText(std::string message) {
        if (texts_.size() >= kMaxTextQueue) texts_.pop_front();  // a client that does not read loses old news
        texts_.push_back(std::move(message));
        writeNext();
    }

    void queueFrame(std::shared_ptr<const std::string> message) {
        // Latest wins. A video frame passed over leaves the client's decoder without the
        // picture the next one refers to: the one after is a key frame.
        if (pendingFrame_ && session_) server_.service.apply(*session_, protocol::KeyFrameRequest{});
        pendingFrame_ = std::move(message);
        writeNext();
    }

    void writeNext() {
        if (writing_ || closed_) return;
        std::shared_ptr<const std::string> message;
        bool binary = false;
        if (!texts_.empty()) {
            message = std::make_shared<const std::string>(std::move(texts_.front()));
            texts_.pop_front();
        } else if (pendingFrame_) {
            message = std::move(pendingFrame_);
            pendingFrame_.reset();
            binary = true;
        } else {
            if (closeRequested_) doClose();
            return;
        }
        writing_ = true;
        ws_.binary(binary);
        ws_.async_write(asio::buffer(*message), [self = shared_from_this(), message](beast::error_code ec, std::size_t) {
            self->writing_ = false;
            if (ec) {
                self->closed_ = true;
                return;
            }
            self->writeNext();
        });
    }

    // Closes after what is queued has gone out (a refusal carries its reason in the close frame).
    void close(websocket::close_code code, std::string reason) {
        if (closeRequested_ || closed_) return;
        closeRequested_ = true;
        closeReason_ = websocket::close_reason(code, reason);
        if (!authenticated_) texts_.clear();  // an unauthenticated socket receives nothing but the refusal
        if (!writing_) writeNext();
    }

    void doClose() {
        if (closed_) return;
        closed_ = true;
        helloTimer_.cancel();
        ws_.async_close(closeReason_, [self = shared_from_this()](beast::error_code) {});
    }

    websocket::stream<beast::tcp_stream> ws_;
    HttpServer::Impl& server_;
    bool authenticated_;
    asio::steady_timer helloTimer_;
    beast::flat_buffer buffer_;
    std::optional<std::uint64_t> session_;
    std::deque<std::string> texts_;
    std::shared_ptr<const std::string> pendingFrame_;
    bool writing_ = false, closeRequested_ = false, closed_ = false;
    websocket::close_reason closeReason_;
};

void startWebSocket(tcp::socket socket, HttpServer::Impl& server, bool authenticated, http::request<http::string_body> request) {
    std::make_shared<WsSession>(std::move(socket), server, authenticated)->run(std::move(request));
}

void closeGoingAway(const std::shared_ptr<WsSession>& session) { session->closeGoingAway(); }

} // namespace glyphcast::net