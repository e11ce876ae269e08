#include "server/net/HttpServer.h"

#include "protocol/Messages.h"
#include "server/service/ApiRequests.h"
#include "server/service/Tar.h"

#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/json.hpp>

#include <atomic>
#include <chrono>
#include <ctime>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

namespace glyphcast::server {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
namespace json = boost::json;
using tcp = net::ip::tcp;
using namespace std::chrono_literals;

constexpr std::size_t kMaxTextQueue = 64;    // queued JSON messages per socket before the oldest go
constexpr auto kHelloTimeout = 10s;          // an unauthenticated socket must say hello by then
constexpr auto kHttpTimeout = 30s;

// ---- request helpers ----

// %XX escapes; '+' is a space only in query strings.
std::string percentDecode(std::string_view s, bool plusIsSpace = false) {
    std::string out;
    out.reserve(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) && std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
            out.push_back(static_cast<char>(std::stoi(std::string(s.substr(i + 1, 2)), nullptr, 16)));
            i += 2;
        } else out.push_back(plusIsSpace && s[i] == '+' ? ' ' : s[i]);
    }
    return out;
}

std::string_view targetPath(std::string_view target) { return target.substr(0, target.find('?')); }

std::optional<std::string> queryParam(std::string_view target, std::string_view name) {
    const std::size_t q = target.find('?');
    if (q == std::string_view::npos) return std::nullopt;
    std::string_view rest = target.substr(q + 1);
    while (!rest.empty()) {
        const std::size_t amp = rest.find('&');
        const std::string_view pair = rest.substr(0, amp);
        const std::size_t eq = pair.find('=');
        if (pair.substr(0, eq) == name) return eq == std::string_view::npos ? std::string() : percentDecode(pair.substr(eq + 1), true);
        if (amp == std::string_view::npos) break;
        rest = rest.substr(amp + 1);
    }
    return std::nullopt;
}

std::optional<std::string> cookie(std::string_view header, std::string_view name) {
    while (!header.empty()) {
        const std::size_t semi = header.find(';');
        std::string_view pair = header.substr(0, semi);
        while (!pair.empty() && pair.front() == ' ') pair.remove_prefix(1);
        const std::size_t eq = pair.find('=');
        if (eq != std::string_view::npos && pair.substr(0, eq) == name) return std::string(pair.substr(eq + 1));
        if (semi == std::string_view::npos) break;
        header = header.substr(semi + 1);
    }
    return std::nullopt;
}

bool sameToken(std::string_view a, std::string_view b) {
    // Constant time for equal lengths: the comparison leaks no prefix.
    if (a.size() != b.size()) return false;
    unsigned char diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
    return diff == 0;
}

// The host name of a Host header or an origin URL, lower case, without port or brackets.
std::string hostName(std::string_view hostPort) {
    if (const std::size_t scheme = hostPort.find("://"); scheme != std::string_view::npos) hostPort = hostPort.substr(scheme + 3);
    std::string host;
    if (!hostPort.empty() && hostPort.front() == '[') {
        const std::size_t close = hostPort.find(']');
        host = std::string(hostPort.substr(1, close == std::string_view::npos ? std::string_view::npos : close - 1));
    } else host = std::string(hostPort.substr(0, hostPort.find(':')));
    for (char& c : host) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return host;
}

bool isLoopbackName(const std::string& host) { return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0; }

std::string contentType(const std::filesystem::path& p) {
    const std::string ext = p.extension().string();
    if (ext == ".html") return "text/html; charset=utf-8";
    if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
    if (ext == ".css") return "text/css; charset=utf-8";
    if (ext == ".svg") return "image/svg+xml";
    if (ext == ".png") return "image/png";
    if (ext == ".ico") return "image/x-icon";
    if (ext == ".json") return "application/json";
    return "application/octet-stream";
}

std::string errorJson(std::string_view code, std::string_view message) {
    return json::serialize(json::object{{"error", json::object{{"code", code}, {"message", message}}}});
}

} // namespace

// ---- state shared by every connection ----

class WsSession;

struct HttpServer::Impl {
    // Declaration order matters: sessions still in the io_context when it is destroyed
    // unregister themselves, so the registry must outlive `ioc`, and the acceptor must not.
    NetConfig config;
    RenderService& service;
    JobManager* jobs = nullptr;  // optional: the /api/jobs endpoints answer 404 without it
    std::mutex mutex;
    std::map<WsSession*, std::weak_ptr<WsSession>> sockets;
    std::atomic<bool> stopping{false};
    std::string cookieName;
    std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
    std::filesystem::path webRoot;  // canonical
    net::io_context ioc;
    tcp::acceptor acceptor;
    std::optional<net::signal_set> signals;

    Impl(NetConfig c, RenderService& s, JobManager* j) : config(std::move(c)), service(s), jobs(j), ioc(std::max(1, config.ioThreads)), acceptor(ioc) {}

    void log(const std::string& line) const {
        if (config.log) config.log(line);
    }
    bool bindIsLoopback() const { return isLoopbackName(hostName(config.bind)); }

    // DNS rebinding: a page on evil.example that resolves to 127.0.0.1 still sends its own
    // Host. On loopback only loopback names (and the allowed origins' hosts) are served.
    bool hostAllowed(std::string_view host) const {
        if (!bindIsLoopback()) return true;  // bound to a network interface: the token guards it
        const std::string name = hostName(host);
        if (isLoopbackName(name)) return true;
        for (const std::string& o : config.allowOrigins)
            if (hostName(o) == name) return true;
        return false;
    }
    // Browsers send Origin on WebSocket handshakes; other clients (the load test) may not.
    bool originAllowed(std::string_view origin, std::string_view host) const {
        if (origin.empty()) return true;
        if (origin == "http://" + std::string(host) || origin == "https://" + std::string(host)) return true;
        for (const std::string& o : config.allowOrigins)
            if (origin == o) return true;
        return false;
    }
    // The token a request carries, from (in order) the Authorization header, the query, the cookie.
    template <class Request>
    std::optional<std::string> presentedToken(const Request& req) const {
        const auto auth = req[http::field::authorization];
        if (auth.starts_with("Bearer ")) return std::string(auth.substr(7));
        if (auto q = queryParam(req.target(), "token")) return q;
        if (auto c = cookie(req[http::field::cookie], cookieName)) return c;
        return std::nullopt;
    }
    bool tokenValid(const std::optional<std::string>& presented) const {
        return !config.token || (presented && sameToken(*presented, *config.token));
    }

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
};

// ---- WebSocket session ----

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
        net::post(ws_.get_executor(), [self = shared_from_this()] { self->close(websocket::close_code::going_away, "server shutting down"); });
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
            net::post(executor, [weak, m = std::move(m)]() mutable {
                if (auto self = weak.lock()) self->queueFrame(std::move(m));
            });
        };
        auto text = [weak, executor](std::string m) {
            net::post(executor, [weak, m = std::move(m)]() mutable {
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
        protocol::ParseResult parsed = parseClientMessage(text, server_.service.config().limits);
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
        pendingFrame_ = std::move(message);  // latest wins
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
        ws_.async_write(net::buffer(*message), [self = shared_from_this(), message](beast::error_code ec, std::size_t) {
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
    net::steady_timer helloTimer_;
    beast::flat_buffer buffer_;
    std::optional<std::uint64_t> session_;
    std::deque<std::string> texts_;
    std::shared_ptr<const std::string> pendingFrame_;
    bool writing_ = false, closeRequested_ = false, closed_ = false;
    websocket::close_reason closeReason_;
};

// ---- HTTP session ----

class HttpSession : public std::enable_shared_from_this<HttpSession> {
public:
    HttpSession(tcp::socket socket, HttpServer::Impl& server) : stream_(std::move(socket)), server_(server) {}

    void run() { net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::read, shared_from_this())); }

private:
    using Request = http::request<http::string_body>;
    using Response = http::response<http::string_body>;

    void read() {
        parser_.emplace();
        parser_->header_limit(16 * 1024);
        parser_->body_limit(server_.config.maxBodyBytes);
        stream_.expires_after(kHttpTimeout);
        http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::onRead, shared_from_this()));
    }

    void onRead(beast::error_code ec, std::size_t) {
        if (ec == http::error::end_of_stream) return shutdown();
        if (ec == http::error::body_limit || ec == http::error::header_limit) {
            Response res{http::status::payload_too_large, 11};
            res.set(http::field::content_type, "application/json");
            res.body() = errorJson("too_large", ec == http::error::body_limit ? "request body over the limit" : "request header over 16 KiB");
            res.keep_alive(false);
            res.prepare_payload();
            return send(std::move(res));
        }
        if (ec) return;
        Request req = parser_->release();
        if (!server_.hostAllowed(req[http::field::host])) return send(error(req, http::status::forbidden, "forbidden", "Host not allowed"));
        if (websocket::is_upgrade(req)) return upgrade(std::move(req));
        dispatch(std::move(req));
    }

    // The API that does not answer at once (a render) or answers in pieces (an archive);
    // everything else is handle()'s.
    void dispatch(Request req) {
        const std::string path(targetPath(req.target()));
        const bool api = path.starts_with("/api/");
        if (api && !server_.tokenValid(server_.presentedToken(req))) return send(error(req, http::status::unauthorized, "unauthorized", "a valid token is required"));
        if (api && req.method() != http::verb::get && req.method() != http::verb::head &&
            !server_.originAllowed(req[http::field::origin], req[http::field::host]))
            return send(error(req, http::status::forbidden, "forbidden", "Origin not allowed (see --allow-origin)"));
        if (path == "/api/render") {
            if (req.method() != http::verb::post) return send(error(req, http::status::method_not_allowed, "method_not_allowed", "POST a JSON body here"));
            return renderStill(std::move(req));
        }
        if (auto id = archiveJob(path); id && req.method() == http::verb::get) return sendArchive(std::move(req), *id);
        if (path.starts_with("/api/jobs")) return send(handleJobs(req, path));
        send(handle(req));
    }

    static std::optional<std::string> archiveJob(std::string_view path) {
        constexpr std::string_view prefix = "/api/jobs/", suffix = "/archive";
        if (!path.starts_with(prefix) || !path.ends_with(suffix) || path.size() <= prefix.size() + suffix.size()) return std::nullopt;
        return std::string(path.substr(prefix.size(), path.size() - prefix.size() - suffix.size()));
    }

    static http::status refusalStatus(int status) { return static_cast<http::status>(status); }

    void renderStill(Request req) {
        auto parsed = parseRenderRequest(req.body(), server_.service.datasets(), server_.service.config().limits);
        if (auto* r = std::get_if<JobRefusal>(&parsed)) return send(error(req, refusalStatus(r->status), r->code, r->message));
        const unsigned version = req.version();
        const bool keepAlive = req.keep_alive();
        auto self = shared_from_this();
        try {
            server_.service.renderStill(std::get<StillRequest>(parsed), [self, version, keepAlive](StillResult result) {
                net::post(self->stream_.get_executor(), [self, version, keepAlive, result = std::move(result)]() mutable {
                    Response res{result.error.empty() ? http::status::ok : http::status::internal_server_error, version};
                    res.set(http::field::server, "glyphcast");
                    res.set(http::field::cache_control, "no-store");
                    res.keep_alive(keepAlive);
                    if (result.error.empty()) {
                        res.set(http::field::content_type, imageContentType(result.format));
                        res.set("X-Render-Ms", std::to_string(result.renderMs));
                        res.set("X-Encode-Ms", std::to_string(result.encodeMs));
                        res.body().assign(reinterpret_cast<const char*>(result.bytes.data()), result.bytes.size());
                    } else {
                        res.set(http::field::content_type, "application/json");
                        res.body() = errorJson("internal", result.error);
                    }
                    res.prepare_payload();
                    self->send(std::move(res));
                });
            });
        } catch (const BadStillRequest& e) {
            send(error(req, http::status::bad_request, "bad_request", e.what()));
        } catch (const StillQueueFull& e) {
            Response res = error(req, http::status::service_unavailable, "queue_full", e.what());
            res.set(http::field::retry_after, "1");
            send(std::move(res));
        }
    }

    Response handleJobs(const Request& req, std::string_view path) {
        if (!server_.jobs) return error(req, http::status::not_found, "not_found", "this server runs no jobs (see --jobs-dir)");
        JobManager& jobs = *server_.jobs;
        const bool get = req.method() == http::verb::get || req.method() == http::verb::head;
        if (path == "/api/jobs" || path == "/api/jobs/") {
            if (get) return jsonResponse(req, toJson(jobs.list()));
            if (req.method() != http::verb::post) return error(req, http::status::method_not_allowed, "method_not_allowed", "GET or POST here");
            auto parsed = parseJobRequest(req.body(), server_.service.datasets(), server_.service.config().limits, jobs.config().maxFrames);
            if (auto* r = std::get_if<JobRefusal>(&parsed)) return error(req, refusalStatus(r->status), r->code, r->message);
            auto submitted = jobs.submit(std::move(std::get<JobRequest>(parsed)));
            if (auto* r = std::get_if<JobRefusal>(&submitted)) {
                Response res = error(req, refusalStatus(r->status), r->code, r->message);
                if (r->status == 503) res.set(http::field::retry_after, "10");
                return res;
            }
            const std::string& id = std::get<std::string>(submitted);
            Response res = jsonResponse(req, toJson(*jobs.status(id)));
            res.result(http::status::accepted);
            res.set(http::field::location, "/api/jobs/" + id);
            return res;
        }
        // /api/jobs/ID[/frames/K]
        std::string_view rest = path.substr(std::string_view("/api/jobs/").size());
        const std::string id(rest.substr(0, rest.find('/')));
        rest = rest.substr(id.size());
        if (rest.empty()) {
            if (req.method() == http::verb::delete_) {
                switch (jobs.remove(id)) {
                case JobManager::Removal::Unknown: return error(req, http::status::not_found, "not_found", "no job " + id);
                case JobManager::Removal::Cancelled: return jsonResponse(req, toJson(*jobs.status(id)));
                case JobManager::Removal::Deleted: return jsonResponse(req, R"({"deleted":true})");
                }
            }
            if (!get) return error(req, http::status::method_not_allowed, "method_not_allowed", "GET or DELETE here");
            const auto st = jobs.status(id);
            if (!st) return error(req, http::status::not_found, "not_found", "no job " + id);
            return jsonResponse(req, toJson(*st));
        }
        constexpr std::string_view framesPrefix = "/frames/";
        if (!rest.starts_with(framesPrefix) || !get) return error(req, http::status::not_found, "not_found", "no such API");
        const std::string k(rest.substr(framesPrefix.size()));
        std::size_t index = 0;
        if (k.empty() || k.size() > 9 || k.find_first_not_of("0123456789") != std::string::npos)
            return error(req, http::status::bad_request, "bad_request", "frame numbers count from 0");
        index = std::stoul(k);
        const auto st = jobs.status(id);
        if (!st) return error(req, http::status::not_found, "not_found", "no job " + id);
        if (index >= st->frames)
            return error(req, http::status::not_found, "not_found", "job " + id + " has " + std::to_string(st->frames) + " frames, numbered from 0");
        const auto file = jobs.frame(id, index);
        if (!file) return error(req, http::status::not_found, "not_found", "frame " + k + " of job " + id + " is not rendered (" + std::to_string(st->framesDone) + " of " + std::to_string(st->frames) + " are)");
        std::ifstream in(*file, std::ios::binary);
        std::ostringstream body;
        body << in.rdbuf();
        if (!in) return error(req, http::status::not_found, "not_found", "frame " + k + " is gone (the job was deleted)");
        Response res{http::status::ok, req.version()};
        res.set(http::field::server, "glyphcast");
        res.set(http::field::content_type, imageContentType(st->format));
        res.set(http::field::cache_control, "no-store");
        res.keep_alive(req.keep_alive());
        if (req.method() != http::verb::head) res.body() = body.str();
        res.prepare_payload();
        return res;
    }

    // The frames of a finished job as one tar, read from disk 64 KiB at a time.
    void sendArchive(Request req, const std::string& id) {
        if (!server_.jobs) return send(error(req, http::status::not_found, "not_found", "this server runs no jobs (see --jobs-dir)"));
        const auto st = server_.jobs->status(id);
        if (!st) return send(error(req, http::status::not_found, "not_found", "no job " + id));
        if (st->state == JobState::Queued || st->state == JobState::Running)
            return send(error(req, http::status::conflict, "not_finished",
                              "job " + id + " is " + std::string(jobStateName(st->state)) + " (" + std::to_string(st->framesDone) + " of " +
                                  std::to_string(st->frames) + " frames); its archive is ready when it ends"));
        const auto files = server_.jobs->frameFiles(id);
        std::vector<TarStream::Entry> entries;
        for (const auto& f : *files) entries.push_back({f.name, f.path, f.size});
        auto stream = std::make_shared<Archive>(std::move(entries), static_cast<std::int64_t>(std::time(nullptr)));
        stream->response = http::response<http::buffer_body>{http::status::ok, req.version()};
        auto& res = stream->response;
        res.set(http::field::server, "glyphcast");
        res.set(http::field::content_type, "application/x-tar");
        res.set(http::field::content_disposition, "attachment; filename=\"" + id + ".tar\"");
        res.set(http::field::cache_control, "no-store");
        res.keep_alive(req.keep_alive());
        res.content_length(stream->tar.size());
        res.body().data = nullptr;
        res.body().more = true;
        stream->serializer.emplace(res);
        stream_.expires_after(kHttpTimeout);
        http::async_write_header(stream_, *stream->serializer, [self = shared_from_this(), stream](beast::error_code ec, std::size_t) {
            if (ec) return;
            self->writeArchive(stream);
        });
    }

    struct Archive {
        Archive(std::vector<TarStream::Entry> entries, std::int64_t mtime) : tar(std::move(entries), mtime) {}
        TarStream tar;
        http::response<http::buffer_body> response;
        std::optional<http::response_serializer<http::buffer_body>> serializer;
        std::vector<char> chunk = std::vector<char>(64 * 1024);
    };

    void writeArchive(const std::shared_ptr<Archive>& a) {
        std::size_t n = 0;
        try {
            n = a->tar.read(a->chunk.data(), a->chunk.size());
        } catch (const std::exception& e) {
            server_.log(std::string("archive: ") + e.what());
            beast::error_code ignored;
            stream_.socket().close(ignored);  // the length is promised: cut the connection
            return;
        }
        a->response.body().data = n ? a->chunk.data() : nullptr;
        a->response.body().size = n;
        a->response.body().more = !a->tar.done();
        stream_.expires_after(kHttpTimeout);
        http::async_write(stream_, *a->serializer, [self = shared_from_this(), a](beast::error_code ec, std::size_t) {
            if (ec == http::error::need_buffer) ec = {};
            if (ec) return;
            if (!a->serializer->is_done()) return self->writeArchive(a);
            if (!a->response.keep_alive()) return self->shutdown();
            self->read();
        });
    }

    Response error(const Request& req, http::status status, std::string_view code, std::string_view message) const {
        Response res{status, req.version()};
        res.set(http::field::server, "glyphcast");
        res.set(http::field::content_type, "application/json");
        res.keep_alive(req.keep_alive());
        res.body() = errorJson(code, message);
        res.prepare_payload();
        return res;
    }

    Response jsonResponse(const Request& req, std::string body) const {
        Response res{http::status::ok, req.version()};
        res.set(http::field::server, "glyphcast");
        res.set(http::field::content_type, "application/json");
        res.set(http::field::cache_control, "no-store");
        res.keep_alive(req.keep_alive());
        res.body() = std::move(body);
        res.prepare_payload();
        return res;
    }

    std::string statsJson() const {
        const RenderService::Stats s = server_.service.stats();
        return json::serialize(json::object{
            {"sessions", s.sessions},
            {"fps", s.fps},
            {"frames", s.frames},
            {"stills", s.stills},
            {"dropped", s.dropped},
            {"render_ms", json::object{{"p50", s.renderP50}, {"p95", s.renderP95}, {"p99", s.renderP99}}},
            {"encode_ms", json::object{{"p50", s.encodeP50}, {"p95", s.encodeP95}, {"p99", s.encodeP99}}},
            {"bytes_sent", s.bytesSent},
            {"memory", json::object{{"host_bytes", s.hostBytes}, {"gpu_bytes", s.gpuBytes}}},
            {"renderer", server_.service.rendererName()},
            {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - server_.started).count()}});
    }

    Response handle(const Request& req) {
        const std::string_view path = targetPath(req.target());
        if (req.method() != http::verb::get && req.method() != http::verb::head)
            return error(req, http::status::method_not_allowed, "method_not_allowed", "only GET and HEAD here (POST: /api/render, /api/jobs)");
        if (path == "/healthz") return jsonResponse(req, R"({"ok":true})");
        if (path.starts_with("/api/")) {
            if (!server_.tokenValid(server_.presentedToken(req))) return error(req, http::status::unauthorized, "unauthorized", "a valid token is required");
            if (path == "/api/datasets") return jsonResponse(req, protocol::toJson(server_.service.datasets()));
            if (path == "/api/stats") return jsonResponse(req, statsJson());
            return error(req, http::status::not_found, "not_found", "no such API");
        }
        // ?token=... on a page: exchanged for a cookie, then the same URL without it (as
        // Jupyter does), so the token leaves the address bar and the history.
        if (auto token = queryParam(req.target(), "token")) {
            if (!server_.tokenValid(token)) return error(req, http::status::unauthorized, "unauthorized", "wrong token");
            Response res{http::status::found, req.version()};
            res.set(http::field::location, std::string(path));
            if (server_.config.token)
                res.set(http::field::set_cookie, server_.cookieName + "=" + *token + "; HttpOnly; SameSite=Strict; Path=/");
            res.keep_alive(req.keep_alive());
            res.prepare_payload();
            return res;
        }
        return file(req, path);
    }

    // A file under the web root, or 404: no "..", no hidden files, no symlink out of the root.
    Response file(const Request& req, std::string_view rawPath) {
        std::string path = percentDecode(rawPath);
        if (path.empty() || path.front() != '/' || path.find('\0') != std::string::npos || path.find('\\') != std::string::npos)
            return error(req, http::status::bad_request, "bad_request", "bad path");
        if (path.back() == '/') path += "index.html";
        std::filesystem::path relative;
        std::string_view rest = std::string_view(path).substr(1);
        while (!rest.empty()) {
            const std::size_t slash = rest.find('/');
            const std::string_view segment = rest.substr(0, slash);
            if (segment.empty() || segment.front() == '.') return error(req, http::status::not_found, "not_found", "no such file");
            relative /= std::string(segment);
            if (slash == std::string_view::npos) break;
            rest = rest.substr(slash + 1);
        }
        std::error_code fsError;
        const std::filesystem::path full = std::filesystem::weakly_canonical(server_.webRoot / relative, fsError);
        const std::string root = server_.webRoot.string() + "/";
        if (fsError || full.string().rfind(root, 0) != 0 || !std::filesystem::is_regular_file(full, fsError))
            return error(req, http::status::not_found, "not_found", "no such file");
        std::ifstream in(full, std::ios::binary);
        std::ostringstream body;
        body << in.rdbuf();
        Response res{http::status::ok, req.version()};
        res.set(http::field::server, "glyphcast");
        res.set(http::field::content_type, contentType(full));
        res.set(http::field::cache_control, "no-cache");
        res.set("X-Content-Type-Options", "nosniff");
        res.set("Content-Security-Policy", "default-src 'self'; img-src 'self' blob: data:; connect-src 'self' ws: wss:");
        res.keep_alive(req.keep_alive());
        if (req.method() != http::verb::head) res.body() = body.str();
        res.prepare_payload();
        if (req.method() == http::verb::head) res.content_length(static_cast<std::uint64_t>(body.str().size()));
        return res;
    }

    void upgrade(Request req) {
        if (targetPath(req.target()) != "/ws") return send(error(req, http::status::not_found, "not_found", "the WebSocket is at /ws"));
        if (!server_.originAllowed(req[http::field::origin], req[http::field::host]))
            return send(error(req, http::status::forbidden, "forbidden", "Origin not allowed (see --allow-origin)"));
        const std::optional<std::string> presented = server_.presentedToken(req);
        if (presented && !server_.tokenValid(presented)) return send(error(req, http::status::unauthorized, "unauthorized", "wrong token"));
        const bool authenticated = server_.tokenValid(presented);  // else the hello must carry it
        std::make_shared<WsSession>(stream_.release_socket(), server_, authenticated)->run(std::move(req));
    }

    void send(Response res) {
        const bool keepAlive = res.keep_alive();
        auto message = std::make_shared<Response>(std::move(res));
        http::async_write(stream_, *message, [self = shared_from_this(), message, keepAlive](beast::error_code ec, std::size_t) {
            if (ec) return;
            if (!keepAlive) return self->shutdown();
            self->read();
        });
    }

    void shutdown() {
        beast::error_code ec;
        stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    }

    beast::tcp_stream stream_;
    HttpServer::Impl& server_;
    beast::flat_buffer buffer_;
    std::optional<http::request_parser<http::string_body>> parser_;
};

void HttpServer::Impl::accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
        if (ec) {
            if (acceptor.is_open() && !stopping) accept();
            return;
        }
        beast::error_code ignored;
        socket.set_option(tcp::no_delay(true), ignored);  // platform.md: 40 ms -> 1.4 ms per frame
        std::make_shared<HttpSession>(std::move(socket), *this)->run();
        accept();
    });
}

std::size_t HttpServer::Impl::closeAll() {
    std::vector<std::shared_ptr<WsSession>> live;
    {
        std::lock_guard lock(mutex);
        for (auto& [raw, weak] : sockets)
            if (auto s = weak.lock()) live.push_back(std::move(s));
    }
    for (auto& s : live) s->closeGoingAway();
    return live.size();
}

HttpServer::HttpServer(NetConfig config, RenderService& service, JobManager* jobs) : impl_(std::make_unique<Impl>(std::move(config), service, jobs)) {
    Impl& m = *impl_;
    std::error_code fsError;
    m.webRoot = std::filesystem::canonical(m.config.webRoot, fsError);
    if (fsError) throw std::runtime_error("web client folder " + m.config.webRoot.string() + ": " + fsError.message());
    beast::error_code ec;
    const auto address = net::ip::make_address(m.config.bind == "localhost" ? "127.0.0.1" : m.config.bind, ec);
    if (ec) throw std::runtime_error("--bind " + m.config.bind + ": not an IP address");
    const tcp::endpoint endpoint(address, m.config.port);
    m.acceptor.open(endpoint.protocol(), ec);
    if (!ec) m.acceptor.set_option(net::socket_base::reuse_address(true), ec);
    if (!ec) m.acceptor.bind(endpoint, ec);
    if (!ec) m.acceptor.listen(net::socket_base::max_listen_connections, ec);
    if (ec) throw std::runtime_error("cannot listen on " + m.config.bind + ":" + std::to_string(m.config.port) + ": " + ec.message());
    m.cookieName = "glyphcast_token_" + std::to_string(m.acceptor.local_endpoint().port());
    m.accept();
}

HttpServer::~HttpServer() {
    stop();
    impl_->ioc.stop();
}

unsigned short HttpServer::port() const { return impl_->acceptor.local_endpoint().port(); }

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
    for (int i = 1; i < m.config.ioThreads; ++i) extra.emplace_back([&m] { m.ioc.run(); });
    m.ioc.run();
    for (auto& t : extra) t.join();
}

void HttpServer::stop() {
    Impl& m = *impl_;
    if (m.stopping.exchange(true)) return;
    net::post(m.ioc, [&m] {
        beast::error_code ec;
        m.acceptor.close(ec);
        if (m.signals) m.signals->cancel(ec);
        const std::size_t closing = m.closeAll();
        // Sockets that do not finish their close handshake in time are cut off.
        auto timer = std::make_shared<net::steady_timer>(m.ioc, closing ? 2000ms : 50ms);
        timer->async_wait([&m, timer](beast::error_code) { m.ioc.stop(); });
    });
}

} // namespace glyphcast::server
