// glyphcast-server in-process on 127.0.0.1, driven by Beast clients: handshakes, frames,
// stills against glyphcast-render, fairness, and bad input that must not hurt anyone else.

#include "protocol/CameraJson.h"
#include "protocol/FrameHeader.h"
#include "protocol/Messages.h"
#include "server/encode/VideoEncoder.h"
#include "server/encode/FrameEncoder.h"
#include "server/encode/ImageFile.h"
#include "server/net/HttpServer.h"
#include "server/service/RenderService.h"
#include "tests/support/TestSupport.h"

#include <boost/asio/connect.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/json.hpp>
#include <gtest/gtest.h>

#include <sys/resource.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>
#include <thread>

namespace glyphcast {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
namespace json = boost::json;
using tcp = asio::ip::tcp;
using namespace std::chrono_literals;

const std::string kToken = "test-token-0123456789abcdef";
const std::string kData = "synthetic:crack?n=20000";

struct Message {
    bool binary = false;
    std::string data;
    json::value text() const { return json::parse(data); }
};

// A WebSocket client with timeouts (async operations run for a bounded time).
class Client {
public:
    beast::error_code connect(unsigned short port, const std::string& target, const std::string& origin = "",
                              http::status* refusal = nullptr) {
        beast::error_code ec;
        tcp::resolver resolver(ioc_);
        asio::connect(ws_.next_layer(), resolver.resolve("127.0.0.1", std::to_string(port)), ec);
        if (ec) return ec;
        ws_.next_layer().set_option(tcp::no_delay(true));
        ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
            if (!origin.empty()) req.set(http::field::origin, origin);
        }));
        websocket::response_type response;
        ws_.handshake(response, "127.0.0.1:" + std::to_string(port), target, ec);
        if (refusal) *refusal = response.result();
        ws_.read_message_max(64 << 20);
        return ec;
    }

    void send(const std::string& text) {
        ws_.text(true);
        ws_.write(asio::buffer(text));
    }

    // The next message, or nullopt on timeout or close (closeCode then says why).
    std::optional<Message> read(std::chrono::milliseconds timeout = 20s) {
        beast::flat_buffer buffer;
        bool done = false;
        beast::error_code result;
        ws_.async_read(buffer, [&](beast::error_code ec, std::size_t) {
            done = true;
            result = ec;
        });
        ioc_.restart();
        ioc_.run_for(timeout);
        if (!done) {
            ws_.next_layer().cancel();
            ioc_.restart();
            ioc_.run();
            return std::nullopt;
        }
        if (result) {
            closeCode = static_cast<websocket::close_code>(ws_.reason().code);
            return std::nullopt;
        }
        return Message{ws_.got_binary(), beast::buffers_to_string(buffer.data())};
    }

    // Reads until a message of `type` (text) or a frame (type "frame"), acking frames on the way
    // when asked; fails the test on timeout.
    std::optional<Message> until(const std::string& type, bool ack = true, std::chrono::milliseconds timeout = 30s) {
        const auto end = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < end) {
            auto m = read(std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()));
            if (!m) break;
            if (m->binary) {
                if (type == "frame") return m;
                if (ack) sendAck(*m);
                continue;
            }
            if (m->text().as_object().at("type").as_string() == type) return m;
        }
        ADD_FAILURE() << "no \"" << type << "\" message arrived";
        return std::nullopt;
    }

    void sendAck(const Message& frame) {
        const auto h = protocol::decodeFrameHeader(std::span(reinterpret_cast<const std::uint8_t*>(frame.data.data()), frame.data.size()));
        ASSERT_TRUE(h);
        send(R"({"type":"ack","frame":)" + std::to_string(h->frameId) + "}");
    }

    websocket::close_code closeCode = websocket::close_code::none;

private:
    asio::io_context ioc_;
    websocket::stream<tcp::socket> ws_{ioc_};
};

std::string cameraJson(const protocol::Camera& c, std::uint64_t seq) {
    char buffer[512];
    std::snprintf(buffer, sizeof buffer, R"({"type":"camera","seq":%llu,"eye":[%.17g,%.17g,%.17g],"target":[%.17g,%.17g,%.17g],"up":[%.17g,%.17g,%.17g],"fov":%.17g})",
                  static_cast<unsigned long long>(seq), c.eye.x, c.eye.y, c.eye.z, c.target.x, c.target.y, c.target.z, c.up.x, c.up.y, c.up.z,
                  c.fovYDegrees);
    return buffer;
}

protocol::FrameHeader headerOf(const Message& m) {
    std::string error;
    const auto h = protocol::decodeFrameHeader(std::span(reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()), &error);
    EXPECT_TRUE(h) << error;
    return h.value_or(protocol::FrameHeader{});
}

view::Image imageOf(const Message& m) {
    return encode::decodeImage(std::span(reinterpret_cast<const std::uint8_t*>(m.data.data()) + protocol::FrameHeader::kBytes,
                                 m.data.size() - protocol::FrameHeader::kBytes));
}

// An HTTP GET; returns the status and fills `body`.
http::status get(unsigned short port, const std::string& target, std::string* body = nullptr, const std::string& host = "",
                 const std::string& authorization = "") {
    asio::io_context ioc;
    beast::tcp_stream stream(ioc);
    tcp::resolver resolver(ioc);
    stream.connect(resolver.resolve("127.0.0.1", std::to_string(port)));
    http::request<http::empty_body> req{http::verb::get, target, 11};
    req.set(http::field::host, host.empty() ? "127.0.0.1:" + std::to_string(port) : host);
    if (!authorization.empty()) req.set(http::field::authorization, authorization);
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response<http::string_body> res;
    http::read(stream, buffer, res);
    if (body) *body = res.body();
    return res.result();
}

struct HttpReply {
    http::status status{};
    std::string body;
    std::string contentType;
    std::string location;
};

// Any HTTP request with the token as a bearer (unless `token` is false).
HttpReply request(unsigned short port, http::verb verb, const std::string& target, const std::string& body = "", bool token = true) {
    asio::io_context ioc;
    beast::tcp_stream stream(ioc);
    tcp::resolver resolver(ioc);
    stream.connect(resolver.resolve("127.0.0.1", std::to_string(port)));
    http::request<http::string_body> req{verb, target, 11};
    req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
    if (token) req.set(http::field::authorization, "Bearer " + kToken);
    if (!body.empty()) {
        req.set(http::field::content_type, "application/json");
        req.body() = body;
    }
    req.prepare_payload();
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(256 << 20);
    http::read(stream, buffer, parser);
    const auto& res = parser.get();
    return {res.result(), res.body(), std::string(res[http::field::content_type]), std::string(res[http::field::location])};
}

std::string errorMessage(const HttpReply& r) {
    boost::system::error_code ec;
    const json::value v = json::parse(r.body, ec);
    if (ec || !v.is_object() || !v.as_object().contains("error")) return "(not an error body: " + r.body.substr(0, 200) + ")";
    return std::string(v.at("error").at("message").as_string());
}

view::Image decodeBody(const std::string& body) { return encode::decodeImage(std::span(reinterpret_cast<const std::uint8_t*>(body.data()), body.size())); }

class Server : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        service::ServiceConfig sc;
        sc.datasets = {{"crack", kData}, {"other", "synthetic:random?n=5000"}};
        sc.stillDelay = 150ms;
        sc.maxSessions = 8;
        service = new service::RenderService(sc);
        net::NetConfig nc;
        nc.port = 0;
        nc.token = kToken;
        nc.webRoot = GLYPHCAST_WEB_ROOT;
        // One folder per process: ctest runs each test in its own, in parallel.
        jobsDir = test::outputDir() / ("server-jobs-" + std::to_string(::getpid()));
        std::filesystem::remove_all(jobsDir);
        service::JobConfig jc;
        jc.directory = jobsDir;
        jc.maxActive = 2;
        jc.maxFrames = 500;
        jobs = new service::JobManager(*service, jc);
        http = new net::HttpServer(nc, *service, jobs);
        port = http->port();
        thread = std::thread([] { http->run(); });
    }
    static void TearDownTestSuite() {
        http->stop();
        thread.join();
        service->stop();
        delete jobs;
        delete http;
        delete service;
        std::filesystem::remove_all(jobsDir);
    }

    // An authenticated client that has its welcome, a viewport and the given camera.
    static std::unique_ptr<Client> viewer(const protocol::Camera& camera, int w = 160, int h = 120, const std::string& settings = "") {
        auto c = std::make_unique<Client>();
        EXPECT_FALSE(c->connect(port, "/ws?token=" + kToken));
        c->until("welcome");
        c->send(R"({"type":"viewport","width":)" + std::to_string(w) + R"(,"height":)" + std::to_string(h) + "}");
        if (!settings.empty()) c->send(settings);
        c->send(cameraJson(camera, 1));
        return c;
    }

    static protocol::Camera front() {
        const protocol::Box3 b{{0, 0, 0}, {240, 120, 60}};
        return protocol::namedView(protocol::ViewName::Front, b, 4.0 / 3.0);
    }

    static inline service::RenderService* service = nullptr;
    static inline net::HttpServer* http = nullptr;
    static inline service::JobManager* jobs = nullptr;
    static inline std::filesystem::path jobsDir;
    static inline std::thread thread;
    static inline unsigned short port = 0;
};

TEST_F(Server, HandshakeWithTheTokenIsWelcomed) {
    Client c;
    ASSERT_FALSE(c.connect(port, "/ws?token=" + kToken));
    const auto w = c.until("welcome");
    ASSERT_TRUE(w);
    const json::value v = w->text();
    const json::object& o = v.as_object();
    EXPECT_EQ(o.at("dataset").as_string(), "crack");
    EXPECT_EQ(o.at("datasets").as_array().size(), 2u);

    Client hello;  // or with the token in the hello message
    ASSERT_FALSE(hello.connect(port, "/ws"));
    hello.send(R"({"type":"hello","token":")" + kToken + R"("})");
    EXPECT_TRUE(hello.until("welcome"));
}

TEST_F(Server, WithoutTheTokenASocketGetsOnlyARefusal) {
    Client wrong;
    http::status status{};
    EXPECT_TRUE(wrong.connect(port, "/ws?token=nope", "", &status));
    EXPECT_EQ(status, http::status::unauthorized);

    Client none;  // upgraded, but nothing is sent until a hello with the token
    ASSERT_FALSE(none.connect(port, "/ws"));
    none.send(R"({"type":"viewport","width":64,"height":64})");
    const auto m = none.read(5s);
    EXPECT_FALSE(m) << "an unauthenticated socket was sent " << (m ? m->data : "");
    EXPECT_EQ(none.closeCode, websocket::close_code::policy_error);

    Client badHello;
    ASSERT_FALSE(badHello.connect(port, "/ws"));
    badHello.send(R"({"type":"hello","token":"guess"})");
    EXPECT_FALSE(badHello.read(5s));
    EXPECT_EQ(badHello.closeCode, websocket::close_code::policy_error);
}

TEST_F(Server, AForeignOriginIsRefused) {
    Client c;
    http::status status{};
    EXPECT_TRUE(c.connect(port, "/ws?token=" + kToken, "http://evil.example", &status));
    EXPECT_EQ(status, http::status::forbidden);
    Client same;
    EXPECT_FALSE(same.connect(port, "/ws?token=" + kToken, "http://127.0.0.1:" + std::to_string(port)));
}

TEST_F(Server, ACameraGetsAJpegOfTheAskedSizeThenALosslessStillEqualToGlyphcastRender) {
    const protocol::Camera cam = front();
    auto c = viewer(cam, 320, 240, R"({"type":"settings","culling":"none","interactiveQuality":80,"stillFormat":"png"})");
    auto first = c->until("frame");
    ASSERT_TRUE(first);
    protocol::FrameHeader h = headerOf(*first);
    // Frames answer the latest state; the first may predate the settings message.
    while (h.codec != protocol::Codec::Png) {
        EXPECT_EQ(h.codec, protocol::Codec::Jpeg);
        EXPECT_EQ(h.kind, protocol::FrameKind::Interactive);
        EXPECT_EQ(h.width, 320u);
        EXPECT_EQ(h.height, 240u);
        EXPECT_EQ(h.cameraSeq, 1u);
        const view::Image jpeg = imageOf(*first);
        EXPECT_EQ(jpeg.width, 320);
        EXPECT_EQ(jpeg.height, 240);
        c->sendAck(*first);
        first = c->until("frame");
        ASSERT_TRUE(first);
        h = headerOf(*first);
    }
    EXPECT_EQ(h.kind, protocol::FrameKind::Still);
    const view::Image still = imageOf(*first);
    // Nothing changed since: nothing more is rendered (the still's stats message aside).
    c->sendAck(*first);
    for (auto m = c->read(1500ms); m; m = c->read(1500ms)) EXPECT_FALSE(m->binary) << "a frame although nothing changed";

    // The same camera through glyphcast-render.
    const std::string out = (test::outputDir() / "server-still-reference.png").string();
    const std::string command = std::string(GLYPHCAST_RENDER_EXE) + " --renderer gl --data '" + kData + "' --camera '" + protocol::cameraToJson(cam) +
                                "' --size 320x240 --culling none --out " + out + " > /dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    const view::Image reference = encode::readImageFile(out);
    ASSERT_EQ(still.width, reference.width);
    EXPECT_TRUE(still.rgba == reference.rgba) << "the still differs from glyphcast-render's image";
}

TEST_F(Server, TwoClientsGetTheirOwnViews) {
    const protocol::Camera a = front();
    protocol::Camera b = protocol::orbit(a, 3.14159, 0.0);
    auto ca = viewer(a), cb = viewer(b);
    const auto fa = ca->until("frame"), fb = cb->until("frame");
    ASSERT_TRUE(fa && fb);
    EXPECT_NE(imageOf(*fa).rgba, imageOf(*fb).rgba);
}

// A viewer that leaves gives its view history back, and /api/stats says so at once, not only
// at the next frame someone else gets.
TEST_F(Server, AViewerThatLeavesGivesItsMemoryBackInTheStatistics) {
    auto gpuBytes = [] {
        std::string body;
        EXPECT_EQ(get(port, "/api/stats", &body, "", "Bearer " + kToken), http::status::ok);
        return json::parse(body).at("memory").at("gpu_bytes").to_number<std::uint64_t>();
    };
    std::uint64_t withViewer = 0;
    {
        auto c = viewer(front(), 320, 240);
        ASSERT_TRUE(c->until("frame"));
        withViewer = gpuBytes();
    }
    std::uint64_t now = withViewer;
    for (int i = 0; i < 100 && now >= withViewer; ++i) {
        std::this_thread::sleep_for(50ms);
        now = gpuBytes();
    }
    // Its next frame's hole fill alone is a list of one 24-byte glyph a pixel.
    EXPECT_LE(now + 320ull * 240 * 24, withViewer) << "with the viewer " << withViewer << " B, after it left " << now << " B";
}

TEST_F(Server, AClientThatNeverReadsCostsOneFrameAndDoesNotSlowAnother) {
    const std::uint64_t before = service->stats().frames;
    auto stalled = viewer(front(), 640, 480);  // never reads again, never acks
    auto active = viewer(front());
    protocol::Camera cam = front();
    int frames = 0;
    for (std::uint64_t seq = 2; seq < 12; ++seq) {
        auto f = active->until("frame");
        ASSERT_TRUE(f);
        active->sendAck(*f);
        ++frames;
        cam = protocol::orbit(cam, 0.1, 0.0);
        active->send(cameraJson(cam, seq));
    }
    EXPECT_EQ(frames, 10);
    // The stalled client got one frame (unacknowledged: nothing more), the active one 10+.
    const std::uint64_t rendered = service->stats().frames - before;
    EXPECT_LE(rendered, 10u + 2u + 2u);
}

TEST_F(Server, BadInputGetsItsErrorWhileAnotherClientKeepsReceiving) {
    auto watcher = viewer(front());
    auto bad = viewer(front());
    bad->until("frame", false);
    const std::pair<std::string, std::string> cases[] = {
        {"{not json", "bad_json"},
        {R"({"type":"camera","seq":2,"eye":[0,0,1e999],"target":[0,0,0]})", "bad_message"},
        {R"({"type":"camera","seq":2,"eye":[1,1,1],"target":[1,1,1]})", "bad_message"},
        {R"({"type":"viewport","width":100000,"height":10})", "bad_message"},
        {R"({"type":"fly"})", "unknown_type"},
        {R"({"type":"settings","dataset":"nowhere"})", "unknown_dataset"},
        {R"({"type":"settings","timestep":5})", "bad_message"},
    };
    protocol::Camera cam = front();
    std::uint64_t seq = 2;
    for (const auto& [text, code] : cases) {
        bad->send(text);
        const auto e = bad->until("error", false);
        ASSERT_TRUE(e) << text;
        EXPECT_EQ(e->text().as_object().at("code").as_string(), code) << text;
        // Meanwhile the other client moves and keeps getting frames.
        auto f = watcher->until("frame");
        ASSERT_TRUE(f);
        watcher->sendAck(*f);
        cam = protocol::orbit(cam, 0.2, 0.0);
        watcher->send(cameraJson(cam, seq++));
    }
    // Over 64 KiB: Beast closes that socket ("message too big"); the other is unaffected.
    bad->send(R"({"type":"ping","t":")" + std::string(70000, 'x') + R"("})");
    EXPECT_FALSE(bad->read(5s));
    EXPECT_EQ(bad->closeCode, websocket::close_code::too_big);
    EXPECT_TRUE(watcher->until("frame"));
}

TEST_F(Server, HttpApiAndStaticFilesAreGuarded) {
    std::string body;
    EXPECT_EQ(get(port, "/healthz", &body), http::status::ok);
    EXPECT_EQ(body, R"({"ok":true})");
    EXPECT_EQ(get(port, "/api/stats", &body), http::status::unauthorized);
    EXPECT_EQ(get(port, "/api/stats", &body, "", "Bearer " + kToken), http::status::ok);
    const json::object stats = json::parse(body).as_object();
    EXPECT_TRUE(stats.contains("sessions"));
    EXPECT_TRUE(stats.at("render_ms").as_object().contains("p95"));
    const json::object& cache = stats.at("cache").as_object();
    for (const char* field : {"budget_bytes", "bytes", "timesteps", "loading", "loads", "failed_loads", "evictions", "hits", "misses", "load_ms_mean", "kept_layouts"})
        EXPECT_TRUE(cache.contains(field)) << "cache." << field << ", as docs/PROTOCOL.md lists it";
    EXPECT_EQ(cache.at("kept_layouts").to_number<std::uint64_t>(), 0u) << "one timestep: nothing to keep a layout from";
    EXPECT_EQ(get(port, "/api/datasets?token=" + kToken, &body), http::status::ok);
    EXPECT_NE(body.find("\"crack\""), std::string::npos);
    EXPECT_EQ(get(port, "/", &body), http::status::ok);
    EXPECT_NE(body.find("<canvas"), std::string::npos);
    EXPECT_EQ(get(port, "/index.html?x=1", &body), http::status::ok);
    EXPECT_EQ(get(port, "/../CMakeLists.txt"), http::status::not_found);
    EXPECT_EQ(get(port, "/%2e%2e/CMakeLists.txt"), http::status::not_found);
    EXPECT_EQ(get(port, "/.git/config"), http::status::not_found);
    EXPECT_EQ(get(port, "/", nullptr, "evil.example"), http::status::forbidden);
    EXPECT_EQ(get(port, "/?token=" + kToken), http::status::found);
    EXPECT_EQ(get(port, "/?token=wrong"), http::status::unauthorized);
}

// A GET with its Host and Cookie headers; the status and the headers that matter here.
struct Headers {
    http::status status{};
    std::string location, setCookie;
};
Headers getHeaders(unsigned short port, const std::string& target, const std::string& host, const std::string& cookie = "") {
    asio::io_context ioc;
    beast::tcp_stream stream(ioc);
    tcp::resolver resolver(ioc);
    stream.connect(resolver.resolve("127.0.0.1", std::to_string(port)));
    http::request<http::empty_body> req{http::verb::get, target, 11};
    req.set(http::field::host, host);
    if (!cookie.empty()) req.set(http::field::cookie, cookie);
    http::write(stream, req);
    beast::flat_buffer buffer;
    http::response<http::string_body> res;
    http::read(stream, buffer, res);
    return {res.result(), std::string(res[http::field::location]), std::string(res[http::field::set_cookie])};
}

TEST_F(Server, NoRebindingNoOpenRedirectAndACookieThatIsNotTheToken) {
    const std::string self = "127.0.0.1:" + std::to_string(port);
    EXPECT_EQ(getHeaders(port, "/", "127.evil.example:" + std::to_string(port)).status, http::status::forbidden) << "DNS rebinding";
    EXPECT_EQ(getHeaders(port, "/", "localhost:" + std::to_string(port)).status, http::status::ok);

    const Headers redirect = getHeaders(port, "//evil.example/?token=" + kToken, self);
    EXPECT_EQ(redirect.status, http::status::found);
    EXPECT_EQ(redirect.location, "/evil.example/") << "never to another site";

    const Headers page = getHeaders(port, "/?token=" + kToken, self);
    ASSERT_EQ(page.status, http::status::found);
    EXPECT_EQ(page.location, "/");
    EXPECT_EQ(page.setCookie.find(kToken), std::string::npos) << "the cookie is not the token: " << page.setCookie;
    EXPECT_NE(page.setCookie.find("Max-Age="), std::string::npos) << page.setCookie;
    const std::string nameValue = page.setCookie.substr(0, page.setCookie.find(';'));
    const std::string name = nameValue.substr(0, nameValue.find('='));
    EXPECT_EQ(getHeaders(port, "/api/datasets", self, nameValue).status, http::status::ok) << "the session cookie serves the page's API calls";
    EXPECT_EQ(getHeaders(port, "/api/datasets", self, name + "=" + kToken).status, http::status::unauthorized) << "the raw token is no cookie";
}

// ---- the HTTP render API and movie jobs ----

// Files of a ustar archive: name -> contents. Fails the test on a malformed archive.
std::map<std::string, std::string> untar(const std::string& tar) {
    std::map<std::string, std::string> files;
    std::size_t at = 0;
    while (at + 512 <= tar.size()) {
        const std::string_view h(tar.data() + at, 512);
        if (h.find_first_not_of('\0') == std::string_view::npos) return files;  // the end blocks
        EXPECT_EQ(h.substr(257, 5), "ustar");
        unsigned sum = 0;
        for (std::size_t i = 0; i < 512; ++i) sum += (i >= 148 && i < 156) ? ' ' : static_cast<unsigned char>(h[i]);
        EXPECT_EQ(std::stoul(std::string(h.substr(148, 6)), nullptr, 8), sum) << "header checksum";
        const std::string name(h.substr(0, h.find('\0')));
        const std::size_t size = std::stoul(std::string(h.substr(124, 11)), nullptr, 8);
        if (at + 512 + size > tar.size()) {
            ADD_FAILURE() << "archive cut short in " << name;
            return files;
        }
        files[name] = tar.substr(at + 512, size);
        at += 512 + (size + 511) / 512 * 512;
    }
    ADD_FAILURE() << "archive without its end blocks";
    return files;
}

// Polls a job until it leaves queued/running; returns its last status.
json::object waitForJob(unsigned short port, const std::string& id, std::chrono::seconds timeout = 120s) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    json::object st;
    while (std::chrono::steady_clock::now() < end) {
        const HttpReply r = request(port, http::verb::get, "/api/jobs/" + id);
        EXPECT_EQ(r.status, http::status::ok) << r.body;
        st = json::parse(r.body).as_object();
        const std::string state(st.at("state").as_string());
        if (state != "queued" && state != "running") return st;
        std::this_thread::sleep_for(50ms);
    }
    ADD_FAILURE() << "job " << id << " did not finish";
    return st;
}

std::string renderReference(const protocol::Camera& cam, int w, int h, const std::string& name, const std::string& extra = "") {
    const std::string out = (test::outputDir() / name).string();
    const std::string engine = extra.find("--renderer") == std::string::npos ? " --renderer gl" : "";  // the fixture's server is GL's
    const std::string command = std::string(GLYPHCAST_RENDER_EXE) + engine + " --data '" + kData + "' --camera '" + protocol::cameraToJson(cam) + "' --size " +
                                std::to_string(w) + "x" + std::to_string(h) + extra + " --out " + out + " > /dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return out;
}

TEST_F(Server, PostRenderAnswersTheImageEqualToGlyphcastRender) {
    const protocol::Camera cam = front();
    const HttpReply r = request(port, http::verb::post, "/api/render",
                                R"({"dataset":"crack","width":200,"height":150,"format":"png","camera":)" + protocol::cameraToJson(cam) + "}");
    ASSERT_EQ(r.status, http::status::ok) << r.body;
    EXPECT_EQ(r.contentType, "image/png");
    const view::Image image = decodeBody(r.body);
    const view::Image reference = encode::readImageFile(renderReference(cam, 200, 150, "http-render-reference.png"));
    ASSERT_EQ(image.width, 200);
    ASSERT_EQ(image.height, 150);
    EXPECT_TRUE(image.rgba == reference.rgba) << "POST /api/render differs from glyphcast-render";

    const HttpReply jpeg = request(port, http::verb::post, "/api/render", R"({"width":64,"height":48,"format":"jpg","quality":90,"view":"iso"})");
    ASSERT_EQ(jpeg.status, http::status::ok) << jpeg.body;
    EXPECT_EQ(jpeg.contentType, "image/jpeg");
    EXPECT_EQ(decodeBody(jpeg.body).width, 64);
    const HttpReply exr = request(port, http::verb::post, "/api/render", R"({"width":32,"height":32,"format":"exr"})");
    ASSERT_EQ(exr.status, http::status::ok) << exr.body;
    EXPECT_EQ(exr.contentType, "image/x-exr");
    EXPECT_EQ(exr.body.substr(0, 4), std::string("\x76\x2f\x31\x01", 4));  // the OpenEXR magic
}

TEST_F(Server, BadRenderAndJobRequestsAreAnsweredWithTheirError) {
    struct Case {
        http::verb verb;
        std::string target, body;
        http::status status;
        std::string message;  // a part of it
    };
    const std::vector<Case> cases = {
        {http::verb::post, "/api/render", "{", http::status::bad_request, "not valid JSON"},
        {http::verb::post, "/api/render", "[1]", http::status::bad_request, "must be a JSON object"},
        {http::verb::post, "/api/render", R"({"format":"gif"})", http::status::bad_request, "\"format\" must be png, jpg or exr"},
        {http::verb::post, "/api/render", R"({"dataset":"nope"})", http::status::not_found, "no data set named \"nope\""},
        {http::verb::post, "/api/render", R"({"width":0})", http::status::bad_request, "\"width\" must be an integer in 1..4096"},
        {http::verb::post, "/api/render", R"({"height":100000})", http::status::bad_request, "\"height\" must be an integer in 1..4096"},
        {http::verb::post, "/api/render", R"({"camera":{"eye":[0,0,1e999],"target":[0,0,0]}})", http::status::bad_request, "\"camera\""},
        {http::verb::post, "/api/render", R"({"camera":{"eye":[1,1,1],"target":[1,1,1]}})", http::status::bad_request, "coincide"},
        {http::verb::post, "/api/render", R"({"timestep":3})", http::status::bad_request, "timestep 3 of \"crack\", which has 1"},
        {http::verb::post, "/api/render", R"({"colourBy":"charge"})", http::status::bad_request, "no column \"charge\""},
        {http::verb::post, "/api/render", R"({"zoom":2})", http::status::bad_request, "unknown field \"zoom\""},
        {http::verb::get, "/api/render", "", http::status::method_not_allowed, "POST"},
        {http::verb::post, "/api/jobs", R"({"frames":3})", http::status::bad_request, "a job needs a \"path\""},
        {http::verb::post, "/api/jobs", R"({"path":{"keyframes":[{"time":0,"eye":[0,0,1]}]}})", http::status::bad_request,
         "\"path\": keyframe 0 needs \"target\""},
        {http::verb::post, "/api/jobs", R"({"path":{"orbit":{}},"frames":501})", http::status::bad_request, "\"frames\" must be an integer in 1..500"},
        {http::verb::post, "/api/jobs", R"({"path":{"orbit":{"duration":60}},"fps":30})", http::status::bad_request, "1800 frames; the limit is 500"},
        {http::verb::post, "/api/jobs", R"({"path":{"orbit":{}},"timesteps":[0,4]})", http::status::bad_request, "unknown field"},
        {http::verb::post, "/api/jobs", R"({"path":{"orbit":{},"timesteps":[0,4]},"frames":5})", http::status::bad_request,
         "timestep 1 of \"crack\", which has 1"},
        {http::verb::post, "/api/jobs", R"({"path":{"orbit":{}},"width":5000})", http::status::bad_request, "\"width\""},
        {http::verb::get, "/api/jobs/0123456789abcdef", "", http::status::not_found, "no job 0123456789abcdef"},
        {http::verb::get, "/api/jobs/0123456789abcdef/archive", "", http::status::not_found, "no job"},
        {http::verb::delete_, "/api/jobs/0123456789abcdef", "", http::status::not_found, "no job"},
        {http::verb::put, "/api/jobs", "{}", http::status::method_not_allowed, "GET or POST"},
    };
    for (const Case& c : cases) {
        const HttpReply r = request(port, c.verb, c.target, c.body);
        EXPECT_EQ(r.status, c.status) << c.target << " " << c.body << " -> " << r.body;
        EXPECT_EQ(r.contentType, "application/json") << c.body;
        EXPECT_NE(errorMessage(r).find(c.message), std::string::npos) << c.body << " -> " << errorMessage(r);
    }
    EXPECT_EQ(request(port, http::verb::post, "/api/render", "{}", false).status, http::status::unauthorized);
    EXPECT_EQ(request(port, http::verb::get, "/api/jobs", "", false).status, http::status::unauthorized);
    // Still serving after all of that.
    EXPECT_EQ(request(port, http::verb::post, "/api/render", R"({"width":16,"height":16})").status, http::status::ok);
}

TEST_F(Server, AJobRendersItsPathToFramesEqualToGlyphcastRenderAndAnArchive) {
    // A linear two-key path sampled at three frames: frame 0 is the first key's camera exactly.
    const protocol::Camera a = front();
    const protocol::Camera b = protocol::orbit(a, 0.4, 0.1);
    auto key = [](double t, const protocol::Camera& c) {
        const std::string j = protocol::cameraToJson(c);
        return R"({"time":)" + std::to_string(t) + "," + j.substr(1, j.size() - 2) + "}";
    };
    const std::string body = R"({"dataset":"crack","width":120,"height":90,"format":"png","frames":3,"path":{"interpolation":"linear","keyframes":[)" +
                             key(0, a) + "," + key(2, b) + "]}}";
    const HttpReply submitted = request(port, http::verb::post, "/api/jobs", body);
    ASSERT_EQ(submitted.status, http::status::accepted) << submitted.body;
    const json::object created = json::parse(submitted.body).as_object();
    const std::string id(created.at("id").as_string());
    EXPECT_EQ(submitted.location, "/api/jobs/" + id);
    EXPECT_EQ(created.at("frames").as_int64(), 3);

    const json::object done = waitForJob(port, id);
    ASSERT_EQ(done.at("state").as_string(), "done") << json::serialize(done);
    EXPECT_EQ(done.at("frames_done").as_int64(), 3);
    EXPECT_EQ(done.at("progress").as_double(), 1.0);

    const HttpReply f0 = request(port, http::verb::get, "/api/jobs/" + id + "/frames/0");
    ASSERT_EQ(f0.status, http::status::ok);
    EXPECT_EQ(f0.contentType, "image/png");
    EXPECT_TRUE(decodeBody(f0.body).rgba == encode::readImageFile(renderReference(a, 120, 90, "job-frame0-reference.png")).rgba)
        << "job frame 0 differs from glyphcast-render";
    const HttpReply f2 = request(port, http::verb::get, "/api/jobs/" + id + "/frames/2");
    ASSERT_EQ(f2.status, http::status::ok);
    EXPECT_TRUE(decodeBody(f2.body).rgba == encode::readImageFile(renderReference(b, 120, 90, "job-frame2-reference.png")).rgba)
        << "job frame 2 differs from glyphcast-render";
    EXPECT_EQ(request(port, http::verb::get, "/api/jobs/" + id + "/frames/3").status, http::status::not_found);
    EXPECT_EQ(request(port, http::verb::get, "/api/jobs/" + id + "/frames/x").status, http::status::bad_request);

    const HttpReply archive = request(port, http::verb::get, "/api/jobs/" + id + "/archive");
    ASSERT_EQ(archive.status, http::status::ok);
    EXPECT_EQ(archive.contentType, "application/x-tar");
    const auto files = untar(archive.body);
    ASSERT_EQ(files.size(), 3u);
    EXPECT_EQ(files.at(id + "/00000.png"), f0.body);
    EXPECT_EQ(files.at(id + "/00002.png"), f2.body);

    const HttpReply list = request(port, http::verb::get, "/api/jobs");
    EXPECT_NE(list.body.find(id), std::string::npos);
    EXPECT_EQ(request(port, http::verb::delete_, "/api/jobs/" + id).status, http::status::ok);  // finished: deleted
    EXPECT_EQ(request(port, http::verb::get, "/api/jobs/" + id).status, http::status::not_found);
    EXPECT_FALSE(std::filesystem::exists(jobsDir / id));
}

TEST_F(Server, AJobAndGlyphcastRenderPathRenderTheSameFrames) {
    const std::string path = R"({"orbit":{"degrees":90,"duration":3},"interpolation":"catmull-rom"})";
    const HttpReply submitted =
        request(port, http::verb::post, "/api/jobs", R"({"width":96,"height":72,"frames":4,"path":)" + path + "}");
    ASSERT_EQ(submitted.status, http::status::accepted) << submitted.body;
    const std::string id(json::parse(submitted.body).at("id").as_string());
    const std::filesystem::path dir = test::outputDir() / "render-path";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "path.json") << path;
    const std::string command = std::string(GLYPHCAST_RENDER_EXE) + " --renderer gl --data '" + kData + "' --path " + (dir / "path.json").string() +
                                " --path-frames 4 --size 96x72 --out " + (dir / "f%03d.png").string() + " > /dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    ASSERT_EQ(waitForJob(port, id).at("state").as_string(), "done");
    for (int k = 0; k < 4; ++k) {
        const HttpReply f = request(port, http::verb::get, "/api/jobs/" + id + "/frames/" + std::to_string(k));
        ASSERT_EQ(f.status, http::status::ok);
        char name[16];
        std::snprintf(name, sizeof name, "f%03d.png", k);
        EXPECT_TRUE(decodeBody(f.body).rgba == encode::readImageFile((dir / name).string()).rgba) << "frame " << k;
    }
    EXPECT_NE(encode::readImageFile((dir / "f000.png").string()).rgba, encode::readImageFile((dir / "f003.png").string()).rgba) << "the camera did not move";
    request(port, http::verb::delete_, "/api/jobs/" + id);
}

TEST_F(Server, AJobCanBeCancelledAndAFullQueueIsRefused) {
    const std::string longJob = R"({"width":64,"height":48,"frames":400,"path":{"orbit":{}}})";
    const HttpReply first = request(port, http::verb::post, "/api/jobs", longJob);
    const HttpReply second = request(port, http::verb::post, "/api/jobs", longJob);
    ASSERT_EQ(first.status, http::status::accepted) << first.body;
    ASSERT_EQ(second.status, http::status::accepted) << second.body;
    const HttpReply third = request(port, http::verb::post, "/api/jobs", longJob);  // two at most (the fixture's limit)
    EXPECT_EQ(third.status, http::status::service_unavailable);
    EXPECT_NE(errorMessage(third).find("queue is full"), std::string::npos) << third.body;
    // Refused before its body is parsed (a 10,000-keyframe path is not sampled to be refused).
    const HttpReply unread = request(port, http::verb::post, "/api/jobs", "this is not JSON");
    EXPECT_EQ(unread.status, http::status::service_unavailable) << unread.body;

    // A viewer is served while the jobs run: interactive frames come first.
    auto viewerClient = viewer(front());
    EXPECT_TRUE(viewerClient->until("frame", true, 10s));

    for (const HttpReply* r : {&first, &second}) {
        const std::string id(json::parse(r->body).at("id").as_string());
        const HttpReply cancelled = request(port, http::verb::delete_, "/api/jobs/" + id);
        ASSERT_EQ(cancelled.status, http::status::ok) << cancelled.body;
        EXPECT_EQ(json::parse(cancelled.body).at("state").as_string(), "cancelled");
        const json::object st = waitForJob(port, id);
        EXPECT_EQ(st.at("state").as_string(), "cancelled");
        EXPECT_LT(st.at("frames_done").as_int64(), 400);
        // Cancelled jobs keep the frames they have; DELETE again removes them.
        EXPECT_EQ(request(port, http::verb::get, "/api/jobs/" + id + "/archive").status, http::status::ok);
        EXPECT_EQ(request(port, http::verb::delete_, "/api/jobs/" + id).status, http::status::ok);
    }
    EXPECT_EQ(request(port, http::verb::post, "/api/jobs", R"({"width":32,"height":32,"frames":1,"path":{"orbit":{}}})").status, http::status::accepted);
}

// The load-test tool against this live server: a few clients for a few seconds, frames for
// every one of them with the server's glyphs and cells, no errors; and a wrong token is
// reported as an error (exit status 1).
TEST_F(Server, TheLoadTestToolGetsFramesForEveryClientWithoutErrors) {
    const std::string out = (test::outputDir() / "loadtest.json").string();
    const std::string base = std::string(GLYPHCAST_LOADTEST_EXE) + " --url ws://127.0.0.1:" + std::to_string(port) + " --size 96x72 --duration 2";
    const std::string command = base + " --token " + kToken + " --clients 3 --json " + out + " > /dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    std::ifstream in(out);
    std::stringstream text;
    text << in.rdbuf();
    const json::object result = json::parse(text.str()).at("result").as_object();
    EXPECT_EQ(result.at("clients").as_int64(), 3);
    EXPECT_EQ(result.at("errors").as_int64(), 0);
    const json::array& clients = result.at("per_client").as_array();
    ASSERT_EQ(clients.size(), 3u);
    for (const json::value& c : clients) {
        EXPECT_GT(c.at("frames").as_int64(), 0) << json::serialize(c);
        EXPECT_GT(c.at("latency_ms").at("p50").as_double(), 0.0);
        EXPECT_GT(c.at("bytes_per_s").as_double(), 0.0);
        // The server's own statistics of those frames, as the page's stats overlay shows them.
        EXPECT_GT(c.at("glyphs_drawn_p50").as_double(), 0.0) << json::serialize(c);
        EXPECT_GT(c.at("cells_visible_percent_p50").as_double(), 0.0) << json::serialize(c);
        EXPECT_LE(c.at("cells_visible_percent_p50").as_double(), 100.0) << json::serialize(c);
    }
    EXPECT_GT(result.at("glyphs_drawn").at("p50").as_double(), 0.0);
    EXPECT_GE(result.at("glyphs_drawn").at("p95").as_double(), result.at("glyphs_drawn").at("p50").as_double());
    const std::string wrong = base + " --token wrong-token --clients 1 --json " + out + " > /dev/null";
    const int status = std::system(wrong.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 1);
    std::ifstream again(out);
    std::stringstream refused;
    refused << again.rdbuf();
    EXPECT_NE(refused.str().find("401"), std::string::npos) << refused.str();
}

// The video stream through the network, as glyphcast-loadtest asks for it: H.264 frames, one
// key frame a client, no JPEG; through an emulated slow link the server finds the link's rate
// from its acknowledgements and sets the stream a budget under it.
TEST_F(Server, TheLoadTestToolGetsVideoAndASlowLinkGetsABudget) {
    if (!encode::videoAvailable()) GTEST_SKIP() << "built without video";
    const std::string out = (test::outputDir() / "loadtest-video.json").string();
    const std::string base = std::string(GLYPHCAST_LOADTEST_EXE) + " --url ws://127.0.0.1:" + std::to_string(port) + " --token " + kToken +
                             " --size 96x72 --rate 0 --step 1 --codec h264 --clients 2 --json " + out;
    auto run = [&](const std::string& extra) {
        const std::string command = base + " " + extra + " > /dev/null";
        EXPECT_EQ(std::system(command.c_str()), 0) << command;
        std::ifstream in(out);
        std::stringstream text;
        text << in.rdbuf();
        return json::parse(text.str()).at("result").as_object();
    };
    const json::object fast = run("--duration 2");
    EXPECT_EQ(fast.at("errors").as_int64(), 0);
    const json::object& stream = fast.at("stream").as_object();
    EXPECT_GT(stream.at("video_frames").as_int64(), 4) << json::serialize(stream);
    EXPECT_EQ(stream.at("jpeg_frames").as_int64(), 0);
    EXPECT_LE(stream.at("key_frames").as_int64(), 2) << "a key frame a client, measured after the first second: at most";
    // A fast link with no maxKbps: no budget, or where the path itself carries only a few
    // Mbit/s (the sanitizer build's client and server process each byte slowly enough that the
    // delays follow the frames' sizes: 1.7-2 Mbit/s seen in CI) a budget of that, far above
    // what the 100 kbit/s link below gets.
    const double fastBudget = stream.at("budget_kbps_p50").as_double();
    EXPECT_TRUE(fastBudget == 0.0 || fastBudget >= 1000.0) << fastBudget << " kbit/s for a fast link with no maxKbps";

    // 100 kbit/s: a frame of a kilobyte or two takes 80 to 160 ms.
    const json::object slow = run("--duration 3 --throttle-kbps 100");
    EXPECT_EQ(slow.at("errors").as_int64(), 0);
    const json::object& s2 = slow.at("stream").as_object();
    EXPECT_GT(s2.at("link_kbps_p50").as_double(), 50.0) << json::serialize(s2);
    EXPECT_LT(s2.at("link_kbps_p50").as_double(), 200.0) << json::serialize(s2);
    EXPECT_GT(s2.at("budget_kbps_p50").as_double(), 0.0);
    EXPECT_LE(s2.at("budget_kbps_p50").as_double(), s2.at("link_kbps_p50").as_double()) << "a budget under the link's rate";
}

// The fault soak in little: a few clients, short lives of every role, against this server (the
// test's own process, so its memory and descriptors are the server's). Every bad message is
// answered with its error, no good one is, nobody is hung up on or stalled, and the descriptors
// are back to where they started once the clients have gone.
TEST_F(Server, ASoakOfEveryKindOfClientEndsWithNothingUnexpectedAndNoDescriptorLeft) {
    const std::string out = (test::outputDir() / ("soak-" + std::to_string(::getpid()) + ".json")).string();
    const std::string command = std::string(GLYPHCAST_SOAK_EXE) + " --url ws://127.0.0.1:" + std::to_string(port) + " --token " + kToken +
                                " --pid " + std::to_string(::getpid()) + " --clients 6 --duration 8 --life 0.5-2 --size 96x72 --sample 1" +
                                " --drain 10 --max-growth 1000 --seed 3 --json " + out + " > /dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    std::ifstream in(out);
    std::stringstream text;
    text << in.rdbuf();
    const json::object r = json::parse(text.str()).as_object();
    EXPECT_FALSE(r.at("crashed").as_bool());
    EXPECT_TRUE(r.at("unexpected").as_object().empty()) << json::serialize(r.at("unexpected"));
    EXPECT_GT(r.at("frames").as_int64(), 0);
    EXPECT_LE(r.at("fds").at("after").as_int64(), r.at("fds").at("before").as_int64());
    std::int64_t lives = 0;
    for (const auto& [role, n] : r.at("lives").as_object()) lives += n.as_int64();
    EXPECT_GT(lives, 6);  // clients came back after leaving
    // Seed 3 gives this run bad-message lives; each bad message got its error (or, past the
    // size limit, its close).
    ASSERT_GT(r.at("lives").at("bad messages").as_int64(), 0);
    std::int64_t answered = 0;
    for (const auto& [kind, n] : r.at("expected").as_object()) answered += n.as_int64();
    EXPECT_GT(answered, 0) << json::serialize(r.at("expected"));
}

TEST_F(Server, ARestartReportsUnfinishedJobsAsFailedAndKeepsFinishedOnes) {
    const std::filesystem::path dir = test::outputDir() / "restart-jobs";
    std::filesystem::remove_all(dir);
    service::JobConfig jc;
    jc.directory = dir;
    std::string id;
    {
        service::JobManager first(*service, jc);
        service::JobRequest job;
        job.still.width = 32;
        job.still.height = 24;
        protocol::CameraSample s;
        s.camera = front();
        job.frames = {s, s};
        auto submitted = first.submit(job);
        ASSERT_TRUE(std::holds_alternative<std::string>(submitted));
        id = std::get<std::string>(submitted);
        for (int i = 0; i < 400 && first.status(id)->state != service::JobState::Done; ++i) std::this_thread::sleep_for(25ms);
        ASSERT_EQ(first.status(id)->state, service::JobState::Done);
        EXPECT_THROW(service::JobManager(*service, jc), std::runtime_error);  // one server per folder
    }
    // A job the server was rendering when it died: its manifest still says running.
    const std::filesystem::path crashed = dir / "00000000deadbeef";
    std::filesystem::create_directories(crashed);
    std::ofstream(crashed / "job.json") << R"({"id":"00000000deadbeef","state":"running","frames":10,"frames_done":4,"dataset":"crack",)"
                                        << R"("width":32,"height":24,"format":"png","elapsed_s":1.5,"order":99})";
    std::ofstream(crashed / "00000.png") << "x";
    service::JobManager second(*service, jc);
    const auto failed = second.status("00000000deadbeef");
    ASSERT_TRUE(failed);
    EXPECT_EQ(failed->state, service::JobState::Failed);
    EXPECT_EQ(failed->framesDone, 1u);  // only what is on disk counts
    EXPECT_EQ(failed->error, "the server stopped before the job finished (1 of 10 frames)");
    const auto kept = second.status(id);
    ASSERT_TRUE(kept);
    EXPECT_EQ(kept->state, service::JobState::Done);
    EXPECT_EQ(kept->framesDone, 2u);
    EXPECT_TRUE(second.frame(id, 1));
}

TEST_F(Server, TheJobFolderSizeLimitDeletesTheOldestFinishedJobsFirst) {
    const std::filesystem::path dir = test::outputDir() / ("limited-jobs-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    service::JobConfig jc;
    jc.directory = dir;
    std::optional<service::JobManager> holder;
    holder.emplace(*service, jc);
    auto runJob = [&](std::size_t frames, int size) {
        service::JobManager& manager = *holder;
        service::JobRequest job;
        job.still.width = size;
        job.still.height = size;
        protocol::CameraSample s;
        s.camera = front();
        job.frames.assign(frames, s);
        auto submitted = manager.submit(job);
        EXPECT_TRUE(std::holds_alternative<std::string>(submitted));
        const std::string id = std::get<std::string>(submitted);
        for (int i = 0; i < 1200 && !(manager.status(id)->state == service::JobState::Done || manager.status(id)->state == service::JobState::Failed); ++i)
            std::this_thread::sleep_for(25ms);
        return id;
    };
    // Measure one job's bytes, then allow about two and a half such jobs.
    const std::string first = runJob(2, 64);
    const std::uint64_t perJob = holder->status(first)->bytes;
    ASSERT_GT(perJob, 0u);
    holder.reset();  // the same folder again, now with a limit
    service::JobConfig limited = jc;
    limited.maxBytes = perJob * 5 / 2;
    holder.emplace(*service, limited);
    service::JobManager& manager = *holder;
    const std::string second = runJob(2, 64);
    ASSERT_EQ(manager.status(second)->state, service::JobState::Done);
    const std::string third = runJob(2, 64);  // over the limit: the oldest finished job goes
    ASSERT_EQ(manager.status(third)->state, service::JobState::Done);
    EXPECT_FALSE(manager.status(first)) << "the oldest job should have been deleted";
    EXPECT_FALSE(std::filesystem::exists(dir / first));
    EXPECT_TRUE(manager.status(second));
    // A job larger than the whole folder fails, naming the limit.
    const std::string huge = runJob(2, 512);
    ASSERT_EQ(manager.status(huge)->state, service::JobState::Failed);
    EXPECT_NE(manager.status(huge)->error.find("the job folder is full"), std::string::npos) << manager.status(huge)->error;
}

// Its own server of one seat: a second viewer is turned away; stopping the server closes
// every WebSocket with "going away" (as SIGINT/SIGTERM do in glyphcast-server).
// --positions 16bit: the server's scenes are quantized as glyphcast-render's are.
// A server of `sc` of its own: the answers to POST /api/render of an iso still at 200 x 150, and
// to GET /api/stats after it.
std::pair<HttpReply, HttpReply> isoStillOfItsOwn(const service::ServiceConfig& sc, protocol::Camera& cam) {
    service::RenderService service(sc);
    net::NetConfig nc;
    nc.port = 0;
    nc.token.reset();
    nc.webRoot = GLYPHCAST_WEB_ROOT;
    net::HttpServer server(nc, service);
    std::thread thread([&] { server.run(); });
    const protocol::Box3 b{{0, 0, 0}, {240, 120, 60}};
    cam = protocol::namedView(protocol::ViewName::Iso, b, 4.0 / 3.0);
    HttpReply r = request(server.port(), http::verb::post, "/api/render", R"({"width":200,"height":150,"format":"png","camera":)" + protocol::cameraToJson(cam) + "}");
    HttpReply stats = request(server.port(), http::verb::get, "/api/stats");
    server.stop();
    thread.join();
    service.stop();
    return {std::move(r), std::move(stats)};
}

TEST(ServerOptions, QuantizedPositionsServeTheSameImageAsGlyphcastRender) {
    service::ServiceConfig sc;
    sc.datasets = {{"crack", kData}};
    sc.positions = data::PositionStorage::Quantized16;
    protocol::Camera cam;
    const HttpReply r = isoStillOfItsOwn(sc, cam).first;
    ASSERT_EQ(r.status, http::status::ok) << r.body;
    const view::Image image = decodeBody(r.body);
    EXPECT_TRUE(image.rgba == encode::readImageFile(renderReference(cam, 200, 150, "http-16bit-reference.png", " --positions 16bit")).rgba);
    EXPECT_FALSE(image.rgba == encode::readImageFile(renderReference(cam, 200, 150, "http-float-reference.png")).rgba)
        << "quantizing moves some silhouette pixels: an image equal to the float one means the option was not applied";
}

// --renderer cpu: scenes held on the host with their trees, frames ray cast; a still is
// glyphcast-render --renderer cpu's image, and /api/stats says which engine runs.
TEST(ServerOptions, TheCpuRendererServesGlyphcastRendersCpuImage) {
    service::ServiceConfig sc;
    sc.datasets = {{"crack", kData}};
    sc.renderer = protocol::RendererKind::Cpu;
    protocol::Camera cam;
    const auto [r, stats] = isoStillOfItsOwn(sc, cam);
    ASSERT_EQ(r.status, http::status::ok) << r.body;
    const view::Image image = decodeBody(r.body);
    const std::string reference = renderReference(cam, 200, 150, "http-cpu-reference.png", " --renderer cpu");
    EXPECT_TRUE(image.rgba == encode::readImageFile(reference).rgba) << "the CPU server's still differs from glyphcast-render --renderer cpu";
    const json::object o = json::parse(stats.body).as_object();
    EXPECT_EQ(o.at("engine").as_string(), "cpu");
    EXPECT_EQ(std::string(o.at("renderer").as_string()).rfind("cpu ray caster, ", 0), 0u) << stats.body;
}

TEST(ServerLimits, AFullServerRefusesAndShutdownSaysGoingAway) {
    service::ServiceConfig sc;
    sc.datasets = {{"small", "synthetic:random?n=1000"}};
    sc.maxSessions = 1;
    service::RenderService service(sc);
    net::NetConfig nc;
    nc.port = 0;
    nc.token.reset();  // --token none
    nc.webRoot = GLYPHCAST_WEB_ROOT;
    net::HttpServer server(nc, service);
    std::thread thread([&] { server.run(); });
    Client c;
    ASSERT_FALSE(c.connect(server.port(), "/ws"));
    EXPECT_TRUE(c.until("welcome"));
    Client second;
    ASSERT_FALSE(second.connect(server.port(), "/ws"));
    const auto refusal = second.until("error");
    ASSERT_TRUE(refusal);
    EXPECT_EQ(refusal->text().as_object().at("code").as_string(), "unavailable");
    EXPECT_FALSE(second.read(5s));
    EXPECT_EQ(second.closeCode, websocket::close_code::try_again_later);
    server.stop();
    EXPECT_FALSE(c.read(5s));
    EXPECT_EQ(c.closeCode, websocket::close_code::going_away);
    thread.join();
    service.stop();
}

// Writes raw request text and reads what comes back until the server closes or `wait` passes.
std::string talk(unsigned short port, const std::string& text, std::chrono::milliseconds wait = 3000ms) {
    asio::io_context ioc;
    beast::tcp_stream stream(ioc);
    tcp::resolver resolver(ioc);
    stream.connect(resolver.resolve("127.0.0.1", std::to_string(port)));
    asio::write(stream, asio::buffer(text));
    stream.expires_after(wait);
    std::string got;
    char buffer[4096];
    beast::error_code ec;
    for (;;) {
        const std::size_t n = stream.read_some(asio::buffer(buffer), ec);
        got.append(buffer, n);
        if (ec) break;
    }
    return got;
}

TEST_F(Server, AStrangersBodyIsNeverReadTheHeadersAreRefusedFirst) {
    const std::string host = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
    // Headers that promise a megabyte, and no body: the refusal comes at once, and the
    // connection closes (the body is not waited for, as the 30 s deadline would).
    const std::string noToken = talk(port, "POST /api/render HTTP/1.1\r\n" + host + "Content-Type: application/json\r\nContent-Length: 1000000\r\n\r\n");
    EXPECT_TRUE(noToken.starts_with("HTTP/1.1 401")) << noToken.substr(0, 200);
    EXPECT_NE(noToken.find("Connection: close"), std::string::npos) << noToken.substr(0, 300);
    const std::string post = talk(port, "POST /index.html HTTP/1.1\r\n" + host + "Content-Length: 1000000\r\n\r\n");
    EXPECT_TRUE(post.starts_with("HTTP/1.1 405")) << post.substr(0, 200);
    const std::string rebound = talk(port, "POST /api/render HTTP/1.1\r\nHost: evil.example\r\nAuthorization: Bearer " + kToken + "\r\nContent-Length: 1000000\r\n\r\n");
    EXPECT_TRUE(rebound.starts_with("HTTP/1.1 403")) << rebound.substr(0, 200);
    // With the token the body is read and judged.
    const std::string bad = talk(port, "POST /api/render HTTP/1.1\r\n" + host + "Authorization: Bearer " + kToken + "\r\nContent-Length: 7\r\nConnection: close\r\n\r\n{\"x\":1}");
    EXPECT_TRUE(bad.starts_with("HTTP/1.1 400")) << bad.substr(0, 200);
    EXPECT_NE(bad.find("unknown field"), std::string::npos) << bad.substr(0, 400);
}

// A server of its own, for a test that changes its limits: a render service on a small data
// set, an HttpServer on a free port without a token (unless `configure` says otherwise), jobs
// when given their config, served on a thread until the object goes.
struct OwnServer {
    explicit OwnServer(const std::function<void(service::ServiceConfig&, net::NetConfig&)>& configure = {},
                       std::optional<service::JobConfig> jobConfig = std::nullopt) {
        service::ServiceConfig sc;
        sc.datasets = {{"small", "synthetic:random?n=1000"}};
        net::NetConfig nc;
        nc.port = 0;
        nc.token.reset();
        nc.webRoot = GLYPHCAST_WEB_ROOT;
        if (configure) configure(sc, nc);
        service = std::make_unique<service::RenderService>(sc);
        if (jobConfig) jobs = std::make_unique<service::JobManager>(*service, *jobConfig);
        http = std::make_unique<net::HttpServer>(nc, *service, jobs.get());
        thread = std::thread([this] { http->run(); });
    }
    ~OwnServer() {
        http->stop();
        thread.join();
        http.reset();
        jobs.reset();
        service->stop();
    }
    unsigned short port() const { return http->port(); }

    std::unique_ptr<service::RenderService> service;
    std::unique_ptr<service::JobManager> jobs;
    std::unique_ptr<net::HttpServer> http;
    std::thread thread;
};

// Several network threads share one acceptor (on its own strand) and the sessions: many clients
// at once each get their answer and their welcome. tests/tsan.sh runs this under ThreadSanitizer.
TEST(ServerLimits, ManyNetworkThreadsServeEveryClientOfABurst) {
    OwnServer server([](service::ServiceConfig& sc, net::NetConfig& nc) {
        sc.maxSessions = 64;
        nc.ioThreads = 4;
    });
    constexpr int kClients = 32;
    std::vector<std::thread> clients;
    std::atomic<int> answered{0}, welcomed{0};
    for (int k = 0; k < kClients; ++k)
        clients.emplace_back([&, k] {
            if (k % 2) {
                if (talk(server.port(), "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", 10000ms).find("200 OK") !=
                    std::string::npos)
                    ++answered;
                return;
            }
            Client c;
            if (c.connect(server.port(), "/ws")) return;
            c.send(R"({"type":"hello","client":"burst"})");
            if (auto m = c.read(10s); m && !m->binary && m->text().as_object().at("type").as_string() == "welcome") ++welcomed;
        });
    for (auto& c : clients) c.join();
    EXPECT_EQ(answered.load(), kClients / 2);
    EXPECT_EQ(welcomed.load(), kClients / 2);
}

TEST(ServerLimits, StrangersAreBoundedInNumberAndTime) {
    OwnServer server([](service::ServiceConfig&, net::NetConfig& nc) {
        nc.token = kToken;
        nc.maxUnauthenticated = 3;
        nc.unauthenticatedTimeout = 1500ms;
    });
    asio::io_context ioc;
    std::vector<std::unique_ptr<tcp::socket>> idle;
    for (int i = 0; i < 3; ++i) {  // connections that say nothing
        idle.push_back(std::make_unique<tcp::socket>(ioc));
        idle.back()->connect({asio::ip::make_address("127.0.0.1"), server.port()});
    }
    // Until they go, a fourth stranger is closed on arrival (its request is never answered).
    bool refused = false;
    for (int attempt = 0; attempt < 20 && !refused; ++attempt) {
        refused = talk(server.port(), "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 1000ms).empty();
        if (!refused) std::this_thread::sleep_for(50ms);  // the idle ones may not be accepted yet
    }
    EXPECT_TRUE(refused) << "a fourth unauthenticated connection was served";
    // A stranger that says nothing is cut off after unauthenticatedTimeout, which frees a place.
    char byte = 0;
    beast::error_code ec;
    idle[0]->read_some(asio::buffer(&byte, 1), ec);
    EXPECT_TRUE(ec == asio::error::eof || ec == asio::error::connection_reset) << ec.message();
    std::string served;
    for (int attempt = 0; attempt < 40 && served.empty(); ++attempt) {
        served = talk(server.port(), "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", 1000ms);
        if (served.empty()) std::this_thread::sleep_for(50ms);
    }
    EXPECT_TRUE(served.starts_with("HTTP/1.1 200")) << served;
}

TEST(ServerLimits, OutOfFileDescriptorsTheAcceptorWaitsInsteadOfSpinning) {
#ifdef GLYPHCAST_SANITIZE
    // UBSan's vptr check probes memory through a pipe: in a process out of descriptors every
    // check fails as "invalid vptr", and the report cannot be symbolized to be suppressed. The
    // normal build runs this test.
    GTEST_SKIP() << "needs file descriptors that UBSan's checks would take";
#endif
    OwnServer server;
    asio::io_context ioc;
    std::vector<std::unique_ptr<tcp::socket>> clients;
    for (int i = 0; i < 4; ++i) {
        clients.push_back(std::make_unique<tcp::socket>(ioc));
        clients.back()->open(tcp::v4());  // their descriptors exist before the limit drops
    }
    rlimit saved{};
    ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &saved), 0);
    int open = 0;
    for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) open += entry.is_symlink() ? 1 : 0;
    rlimit low = saved;
    low.rlim_cur = static_cast<rlim_t>(open);  // no descriptor left for the server's accept
    ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &low), 0);
    for (auto& c : clients) c->connect({asio::ip::make_address("127.0.0.1"), server.port()});  // in the backlog
    std::this_thread::sleep_for(1000ms);
    const std::uint64_t failed = server.http->acceptErrors();
    ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &saved), 0);
    EXPECT_GE(failed, 1u) << "the accept did fail";
    EXPECT_LE(failed, 10u) << "a second of failed accepts is a handful of tries, not a spin";
    // Descriptors back: the waiting connections are taken and served.
    const std::string served = talk(server.port(), "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", 5000ms);
    EXPECT_TRUE(served.starts_with("HTTP/1.1 200")) << served;
}

TEST(ServerLimits, ALongPathIsParsedAndSampledOffTheNetworkThread) {
    test::TempDir dir;
    service::JobConfig jc;
    jc.directory = dir.path() / "jobs";
    jc.maxFrames = 100000;
    OwnServer server([](service::ServiceConfig&, net::NetConfig& nc) { nc.maxBodyBytes = 4 << 20; }, jc);  // one network thread
    std::string keys;
    for (int k = 0; k < 10000; ++k)
        keys += (k ? "," : "") + std::string(R"({"time":)") + std::to_string(k) + R"(,"eye":[)" + std::to_string(100 + k % 7) + R"(,50,300],"target":[1,2,3]})";
    const std::string body = R"({"width":16,"height":16,"frames":100000,"path":{"keyframes":[)" + keys + "]}}";
    asio::io_context ioc;
    tcp::socket slow(ioc);
    slow.connect({asio::ip::make_address("127.0.0.1"), server.port()});
    asio::write(slow, asio::buffer("POST /api/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
                                   "\r\nConnection: close\r\n\r\n" + body));
    std::this_thread::sleep_for(100ms);  // the body is in; its parse and 100,000 samples of 10,000 keyframes (seconds) have begun
    // Meanwhile the network thread answers others: /healthz comes back before the job's answer.
    const std::string health = talk(server.port(), "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", 10000ms);
    EXPECT_TRUE(health.starts_with("HTTP/1.1 200")) << health;
    EXPECT_EQ(slow.available(), 0u) << "the job's answer came first: its path was sampled on the network thread";
    beast::flat_buffer buffer;
    http::response<http::string_body> res;
    beast::error_code ec;
    const auto t0 = std::chrono::steady_clock::now();
    http::read(slow, buffer, res, ec);
    EXPECT_EQ(res.result(), http::status::accepted) << res.body().substr(0, 300);
    std::printf("the job's answer came %.0f ms after /healthz's\n", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (res.result() == http::status::accepted) server.jobs->remove(std::string(json::parse(res.body()).at("id").as_string()));
}

// Stills that wait their turn arrive whole or are refused up front: none is cut mid-body by
// the deadline of the request it answers (issue 14's 24 parallel 4096 x 4096 EXR stills, here
// at a smaller scale with a shorter deadline).
TEST(ServerLimits, StillsThatWaitArriveWholeOrAreRefusedBeforeTheyStart) {
    for (const auto queueWait : {60000ms, 300ms}) {
        OwnServer server([&](service::ServiceConfig& sc, net::NetConfig& nc) {
            sc.datasets = {{"crack", "synthetic:crack?n=100000"}};
            sc.stillQueueWait = queueWait;
            nc.requestTimeout = 400ms;  // shorter than the queue's wait for the last ones
            nc.ioThreads = 2;
        });
        constexpr int kStills = 6;
        std::vector<std::thread> clients;
        std::vector<http::response<http::string_body>> answers(kStills);
        std::vector<std::string> failures(kStills);
        for (int k = 0; k < kStills; ++k)
            clients.emplace_back([&, k] {
                asio::io_context ioc;
                beast::tcp_stream stream(ioc);
                stream.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
                http::request<http::string_body> req{http::verb::post, "/api/render", 11};
                req.set(http::field::host, "127.0.0.1");
                req.set(http::field::content_type, "application/json");
                req.body() = R"({"width":1280,"height":1280,"format":"exr","view":"iso"})";  // 33 MB each: more than a loopback socket holds
                req.prepare_payload();
                http::write(stream, req);
                std::this_thread::sleep_for(700ms);  // a slow link: the answer's write outlasts the request's deadline
                beast::flat_buffer buffer;
                http::response_parser<http::string_body> parser;
                parser.body_limit(64 << 20);
                beast::error_code ec;
                http::read(stream, buffer, parser, ec);  // a body cut short is partial_message or end_of_stream
                if (ec) failures[k] = ec.message();
                else answers[k] = parser.release();
            });
        for (auto& c : clients) c.join();
        int whole = 0, refused = 0;
        for (int k = 0; k < kStills; ++k) {
            ASSERT_TRUE(failures[k].empty()) << "still " << k << " was cut short: " << failures[k] << " (queue wait " << queueWait.count() << " ms)";
            if (answers[k].result() == http::status::ok) {
                ++whole;
                EXPECT_EQ(answers[k].body().size(), std::stoul(std::string(answers[k][http::field::content_length])));
            } else {
                ++refused;
                EXPECT_EQ(answers[k].result(), http::status::service_unavailable) << answers[k].body();
                EXPECT_FALSE(answers[k][http::field::retry_after].empty());
            }
        }
        if (queueWait == 60000ms) EXPECT_EQ(whole, kStills) << "each waited its turn and came whole";
        else EXPECT_GT(refused, 0) << "with a 300 ms wait some are refused before they start";
    }
}

} // namespace
} // namespace glyphcast
