// glyphcast-server in-process on 127.0.0.1, driven by Beast clients: handshakes, frames,
// stills against glyphcast-render, fairness, and bad input that must not hurt anyone else.

#include "protocol/CameraJson.h"
#include "protocol/FrameHeader.h"
#include "protocol/Messages.h"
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

#include <chrono>
#include <cstdlib>
#include <filesystem>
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
        net::connect(ws_.next_layer(), resolver.resolve("127.0.0.1", std::to_string(port)), ec);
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
        ws_.write(net::buffer(text));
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
    net::io_context ioc_;
    websocket::stream<tcp::socket> ws_{ioc_};
};

std::string cameraJson(const Camera& c, std::uint64_t seq) {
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

Image imageOf(const Message& m) {
    return decodeImage(std::span(reinterpret_cast<const std::uint8_t*>(m.data.data()) + protocol::FrameHeader::kBytes,
                                 m.data.size() - protocol::FrameHeader::kBytes));
}

// An HTTP GET; returns the status and fills `body`.
http::status get(unsigned short port, const std::string& target, std::string* body = nullptr, const std::string& host = "",
                 const std::string& authorization = "") {
    net::io_context ioc;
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

class Server : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        ServiceConfig sc;
        sc.datasets = {{"crack", kData}, {"other", "synthetic:random?n=5000"}};
        sc.stillDelay = 150ms;
        sc.maxSessions = 8;
        service = new RenderService(sc);
        NetConfig nc;
        nc.port = 0;
        nc.token = kToken;
        nc.webRoot = GLYPHCAST_WEB_ROOT;
        http = new HttpServer(nc, *service);
        port = http->port();
        thread = std::thread([] { http->run(); });
    }
    static void TearDownTestSuite() {
        http->stop();
        thread.join();
        service->stop();
        delete http;
        delete service;
    }

    // An authenticated client that has its welcome, a viewport and the given camera.
    static std::unique_ptr<Client> viewer(const Camera& camera, int w = 160, int h = 120, const std::string& settings = "") {
        auto c = std::make_unique<Client>();
        EXPECT_FALSE(c->connect(port, "/ws?token=" + kToken));
        c->until("welcome");
        c->send(R"({"type":"viewport","width":)" + std::to_string(w) + R"(,"height":)" + std::to_string(h) + "}");
        if (!settings.empty()) c->send(settings);
        c->send(cameraJson(camera, 1));
        return c;
    }

    static Camera front() {
        const Box3 b{{0, 0, 0}, {240, 120, 60}};
        return namedView(ViewName::Front, b, 4.0 / 3.0);
    }

    static inline RenderService* service = nullptr;
    static inline HttpServer* http = nullptr;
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
    const Camera cam = front();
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
        const Image jpeg = imageOf(*first);
        EXPECT_EQ(jpeg.width, 320);
        EXPECT_EQ(jpeg.height, 240);
        c->sendAck(*first);
        first = c->until("frame");
        ASSERT_TRUE(first);
        h = headerOf(*first);
    }
    EXPECT_EQ(h.kind, protocol::FrameKind::Still);
    const Image still = imageOf(*first);
    // Nothing changed since: nothing more is rendered (the still's stats message aside).
    c->sendAck(*first);
    for (auto m = c->read(1500ms); m; m = c->read(1500ms)) EXPECT_FALSE(m->binary) << "a frame although nothing changed";

    // The same camera through glyphcast-render.
    const std::string out = (test::outputDir() / "server-still-reference.png").string();
    const std::string command = std::string(GLYPHCAST_RENDER_EXE) + " --data '" + kData + "' --camera '" + cameraToJson(cam) +
                                "' --size 320x240 --culling none --out " + out + " > /dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    const Image reference = readImageFile(out);
    ASSERT_EQ(still.width, reference.width);
    EXPECT_TRUE(still.rgba == reference.rgba) << "the still differs from glyphcast-render's image";
}

TEST_F(Server, TwoClientsGetTheirOwnViews) {
    const Camera a = front();
    Camera b = orbit(a, 3.14159, 0.0);
    auto ca = viewer(a), cb = viewer(b);
    const auto fa = ca->until("frame"), fb = cb->until("frame");
    ASSERT_TRUE(fa && fb);
    EXPECT_NE(imageOf(*fa).rgba, imageOf(*fb).rgba);
}

TEST_F(Server, AClientThatNeverReadsCostsOneFrameAndDoesNotSlowAnother) {
    const std::uint64_t before = service->stats().frames;
    auto stalled = viewer(front(), 640, 480);  // never reads again, never acks
    auto active = viewer(front());
    Camera cam = front();
    int frames = 0;
    for (std::uint64_t seq = 2; seq < 12; ++seq) {
        auto f = active->until("frame");
        ASSERT_TRUE(f);
        active->sendAck(*f);
        ++frames;
        cam = orbit(cam, 0.1, 0.0);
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
    Camera cam = front();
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
        cam = orbit(cam, 0.2, 0.0);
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

// Its own server of one seat: a second viewer is turned away; stopping the server closes
// every WebSocket with "going away" (as SIGINT/SIGTERM do in glyphcast-server).
TEST(ServerLimits, AFullServerRefusesAndShutdownSaysGoingAway) {
    ServiceConfig sc;
    sc.datasets = {{"small", "synthetic:random?n=1000"}};
    sc.maxSessions = 1;
    RenderService service(sc);
    NetConfig nc;
    nc.port = 0;
    nc.token.reset();  // --token none
    nc.webRoot = GLYPHCAST_WEB_ROOT;
    HttpServer server(nc, service);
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

} // namespace
} // namespace glyphcast::server
