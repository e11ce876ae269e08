// One HTTP connection: the web client's files, the API (docs/PROTOCOL.md), and the upgrade to
// the frame stream. The routes' answers come from ApiRoutes and StaticFiles; this file sends
// them, renders stills asynchronously and streams job archives.

#include "server/net/ServerImpl.h"

#include "server/net/ApiRoutes.h"
#include "server/net/HttpText.h"
#include "server/net/StaticFiles.h"
#include "server/service/ApiRequests.h"
#include "server/service/Tar.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/websocket/rfc6455.hpp>
#include <boost/json.hpp>

#include <ctime>
#include <vector>

namespace glyphcast::net {
namespace {

namespace websocket = beast::websocket;

class HttpSession : public std::enable_shared_from_this<HttpSession> {
public:
    HttpSession(tcp::socket socket, HttpServer::Impl& server) : stream_(std::move(socket)), server_(server) { ++server_.unauthenticated; }
    ~HttpSession() {
        if (!authenticated_) --server_.unauthenticated;
    }

    void run() { asio::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::read, shared_from_this())); }

private:
    using Request = http::request<http::string_body>;
    using Response = http::response<http::string_body>;

    // The headers first: a request that may not go on is answered (and the connection closed)
    // before its body is read, so a stranger's body never reaches memory.
    void read() {
        parser_.emplace();
        parser_->header_limit(16 * 1024);
        parser_->body_limit(server_.config.maxBodyBytes);
        if (authenticated_) stream_.expires_after(server_.config.requestTimeout);
        else stream_.expires_after(server_.config.unauthenticatedTimeout);
        http::async_read_header(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::onHeader, shared_from_this()));
    }

    void onHeader(beast::error_code ec, std::size_t) {
        if (ec) return onRead(ec, 0);
        const auto& req = parser_->get();
        const std::string_view path = targetPath(req.target());
        const Access::Credential credential = credential_ = server_.credential(req);
        if (credential == Access::Credential::Valid) markAuthenticated();
        auto refuse = [&](protocol::ErrorCode code, std::string_view message) {
            Response res = error(req, code, message);
            res.keep_alive(false);  // the body, if any, is never read
            send(std::move(res));
        };
        if (!server_.access.hostAllowed(req[http::field::host])) return refuse(protocol::ErrorCode::Forbidden, "Host not allowed");
        if (path.starts_with("/api/") && credential != Access::Credential::Valid) return refuse(protocol::ErrorCode::Unauthorized, "a valid token is required");
        if (!path.starts_with("/api/") && req.method() != http::verb::get && req.method() != http::verb::head)
            return refuse(protocol::ErrorCode::MethodNotAllowed, "only GET and HEAD here (POST: /api/render, /api/jobs)");
        if (parser_->is_done()) return onRead({}, 0);
        stream_.expires_after(server_.config.requestTimeout);
        http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::onRead, shared_from_this()));
    }

    void markAuthenticated() {
        if (authenticated_) return;
        authenticated_ = true;
        --server_.unauthenticated;
    }

    void onRead(beast::error_code ec, std::size_t) {
        if (ec == http::error::end_of_stream) return shutdown();
        if (ec == http::error::body_limit || ec == http::error::header_limit) {
            Response res{http::status::payload_too_large, 11};
            res.set(http::field::content_type, "application/json");
            res.body() = errorJson(protocol::ErrorCode::TooLarge, ec == http::error::body_limit ? "request body over the limit" : "request header over 16 KiB");
            res.keep_alive(false);
            res.prepare_payload();
            return send(std::move(res));
        }
        if (ec) return;
        Request req = parser_->release();  // its Host and, for /api/, its credential passed onHeader
        if (websocket::is_upgrade(req)) return upgrade(std::move(req));
        dispatch(std::move(req));
    }

    // The API that does not answer at once (a render) or answers in pieces (an archive);
    // everything else is handle()'s.
    void dispatch(Request req) {
        const std::string path(targetPath(req.target()));
        const bool api = path.starts_with("/api/");
        if (api && req.method() != http::verb::get && req.method() != http::verb::head &&
            !server_.access.originAllowed(req[http::field::origin], req[http::field::host]))
            return send(error(req, protocol::ErrorCode::Forbidden, "Origin not allowed (see --allow-origin)"));
        if (path == "/api/render") {
            if (req.method() != http::verb::post) return send(error(req, protocol::ErrorCode::MethodNotAllowed, "POST a JSON body here"));
            return renderStill(std::move(req));
        }
        if (auto id = archiveJob(path); id && req.method() == http::verb::get) return sendArchive(std::move(req), *id);
        if ((path == "/api/jobs" || path == "/api/jobs/") && req.method() == http::verb::post && server_.jobs) return submitJob(std::move(req));
        if (path.starts_with("/api/jobs")) return send(toResponse(req, jobsReply(server_.jobs, server_.service, methodOf(req), path, req.body())));
        if (path == "/api/bookmarks") return send(toResponse(req, bookmarksReply(server_.bookmarks, server_.service, methodOf(req), req.target(), req.body())));
        send(handle(req));
    }

    static std::optional<std::string> archiveJob(std::string_view path) {
        constexpr std::string_view prefix = "/api/jobs/", suffix = "/archive";
        if (!path.starts_with(prefix) || !path.ends_with(suffix) || path.size() <= prefix.size() + suffix.size()) return std::nullopt;
        return std::string(path.substr(prefix.size(), path.size() - prefix.size() - suffix.size()));
    }

    void renderStill(Request req) {
        auto parsed = service::parseRenderRequest(req.body(), server_.service.datasets(), server_.service.config().limits);
        if (auto* e = std::get_if<protocol::Error>(&parsed)) return send(error(req, e->code, e->message));
        const unsigned version = req.version();
        const bool keepAlive = req.keep_alive();
        auto self = shared_from_this();
        const auto refused = server_.service.renderStill(std::get<service::StillRequest>(parsed), [self, version, keepAlive](service::StillResult result) {
            asio::post(self->stream_.get_executor(), [self, version, keepAlive, result = std::move(result)]() mutable {
                self->send(stillResponse(std::move(result), version, keepAlive));
            });
        });
        if (!refused) return;
        Response res = error(req, refused->code, refused->message);
        if (refused->code == protocol::ErrorCode::QueueFull) res.set(http::field::retry_after, "1");
        send(std::move(res));
    }

    static Response stillResponse(service::StillResult result, unsigned version, bool keepAlive) {
        Response res{http::status::ok, version};
        res.set(http::field::server, "glyphcast");
        res.set(http::field::cache_control, "no-store");
        res.keep_alive(keepAlive);
        if (result.refusal) {  // waited too long in the queue: said before rendering, not late
            res.result(static_cast<http::status>(protocol::httpStatus(result.refusal->code)));
            res.set(http::field::content_type, "application/json");
            res.set(http::field::retry_after, "5");
            res.body() = errorJson(result.refusal->code, result.refusal->message);
        } else if (result.error.empty()) {
            res.set(http::field::content_type, protocol::imageContentType(result.format));
            res.set("X-Render-Ms", std::to_string(result.renderMs));
            res.set("X-Encode-Ms", std::to_string(result.encodeMs));
            res.body().assign(reinterpret_cast<const char*>(result.bytes.data()), result.bytes.size());
        } else {
            res.result(http::status::internal_server_error);
            res.set(http::field::content_type, "application/json");
            res.body() = errorJson(protocol::ErrorCode::Internal, result.error);
        }
        res.prepare_payload();
        return res;
    }

    // A full queue refuses at once; otherwise the request is parsed and its path sampled on the
    // API worker (a 10,000-keyframe path takes a while), and the answer comes back here.
    void submitJob(Request req) {
        if (auto refused = jobRefusedEarly(*server_.jobs)) return send(toResponse(req, std::move(*refused)));
        asio::post(server_.apiWork, [self = shared_from_this(), req = std::move(req)]() mutable {
            Reply reply = net::submitJob(*self->server_.jobs, self->server_.service, req.body());
            asio::post(self->stream_.get_executor(), [self, req = std::move(req), reply = std::move(reply)]() mutable { self->send(toResponse(req, std::move(reply))); });
        });
    }

    // The frames of a finished job as one tar, read from disk 64 KiB at a time.
    void sendArchive(Request req, const std::string& id) {
        if (!server_.jobs) return send(error(req, protocol::ErrorCode::NotFound, "this server runs no jobs (see --jobs-dir)"));
        const auto st = server_.jobs->status(id);
        if (!st) return send(error(req, protocol::ErrorCode::NotFound, "no job " + id));
        if (st->state == service::JobState::Queued || st->state == service::JobState::Running)
            return send(error(req, protocol::ErrorCode::NotFinished, "job " + id + " is " + std::string(service::jobStateName(st->state)) + " (" + std::to_string(st->framesDone) + " of " +
                                  std::to_string(st->frames) + " frames); its archive is ready when it ends"));
        const auto files = server_.jobs->frameFiles(id);
        std::vector<service::TarStream::Entry> entries;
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
        stream_.expires_after(server_.config.requestTimeout);
        http::async_write_header(stream_, *stream->serializer, [self = shared_from_this(), stream](beast::error_code ec, std::size_t) {
            if (ec) return;
            self->writeArchive(stream);
        });
    }

    struct Archive {
        Archive(std::vector<service::TarStream::Entry> entries, std::int64_t mtime) : tar(std::move(entries), mtime) {}
        service::TarStream tar;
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
        stream_.expires_after(server_.config.requestTimeout);
        http::async_write(stream_, *a->serializer, [self = shared_from_this(), a](beast::error_code ec, std::size_t) {
            if (ec == http::error::need_buffer) ec = {};
            if (ec) return;
            if (!a->serializer->is_done()) return self->writeArchive(a);
            if (!a->response.keep_alive()) return self->shutdown();
            self->read();
        });
    }

    Response error(const Request& req, protocol::ErrorCode code, std::string_view message) const {
        return toResponse(req, Reply::error(code, message));
    }

    static Method methodOf(const Request& req) {
        switch (req.method()) {
        case http::verb::get: return Method::Get;
        case http::verb::head: return Method::Head;
        case http::verb::post: return Method::Post;
        case http::verb::delete_: return Method::Delete;
        default: return Method::Other;
        }
    }

    // A route's Reply as the response to `req`.
    static Response toResponse(const Request& req, Reply reply) {
        Response res{static_cast<http::status>(reply.status), req.version()};
        res.set(http::field::server, "glyphcast");
        res.set(http::field::content_type, reply.contentType);
        if (!reply.cacheControl.empty()) res.set(http::field::cache_control, reply.cacheControl);
        for (const auto& [name, value] : reply.headers) res.set(name, value);
        res.keep_alive(req.keep_alive());
        const bool head = req.method() == http::verb::head && reply.fileBody;
        const std::size_t length = reply.body.size();
        if (!head) res.body() = std::move(reply.body);
        res.prepare_payload();
        if (head) res.content_length(static_cast<std::uint64_t>(length));
        return res;
    }

    Response handle(const Request& req) {
        const std::string_view path = targetPath(req.target());
        if (req.method() != http::verb::get && req.method() != http::verb::head)
            return error(req, protocol::ErrorCode::MethodNotAllowed, "only GET and HEAD here (POST: /api/render, /api/jobs)");
        if (path == "/healthz") return toResponse(req, Reply::json(R"({"ok":true})"));
        if (path.starts_with("/api/")) {
            if (path == "/api/datasets") return toResponse(req, datasetsReply(server_.service));
            if (path == "/api/stats") return toResponse(req, statsReply(server_.service, server_.started));
            return error(req, protocol::ErrorCode::NotFound, "no such API");
        }
        // ?token=... on a page: exchanged for a cookie, then the same URL without it (as
        // Jupyter does), so the token leaves the address bar and the history.
        if (auto token = queryParam(req.target(), "token")) {
            if (!server_.tokenValid(token)) return error(req, protocol::ErrorCode::Unauthorized, "wrong token");
            Response res{http::status::found, req.version()};
            res.set(http::field::location, localRedirect(path));
            if (server_.config.token) res.set(http::field::set_cookie, server_.access.openSession());
            res.keep_alive(req.keep_alive());
            res.prepare_payload();
            return res;
        }
        return toResponse(req, staticFile(server_.webRoot, path));
    }

    void upgrade(Request req) {
        if (targetPath(req.target()) != "/ws") return send(error(req, protocol::ErrorCode::NotFound, "the WebSocket is at /ws"));
        if (!server_.access.originAllowed(req[http::field::origin], req[http::field::host]))
            return send(error(req, protocol::ErrorCode::Forbidden, "Origin not allowed (see --allow-origin)"));
        if (credential_ == Access::Credential::Wrong) return send(error(req, protocol::ErrorCode::Unauthorized, "wrong token"));
        const bool authenticated = credential_ == Access::Credential::Valid;  // else the hello must carry it
        startWebSocket(stream_.release_socket(), server_, authenticated, std::move(req));
    }

    // A response gets its own deadline for being written (the request's may have run out while
    // a still waited its turn): the request timeout, and a second more a megabyte for a slow link.
    void send(Response res) {
        const bool keepAlive = res.keep_alive();
        stream_.expires_after(server_.config.requestTimeout + std::chrono::milliseconds(res.body().size() >> 10));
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
    bool authenticated_ = false;  // a request showed the token: counted out of NetConfig::maxUnauthenticated
    Access::Credential credential_ = Access::Credential::Absent;  // the current request's, judged once in onHeader
};

} // namespace

void startHttpSession(tcp::socket socket, HttpServer::Impl& server) { std::make_shared<HttpSession>(std::move(socket), server)->run(); }

} // namespace glyphcast::net