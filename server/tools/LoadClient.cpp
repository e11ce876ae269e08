// glyphcast-loadtest's WebSocket clients (LoadClient.h), on Beast.

#include "server/tools/LoadClient.h"

#include "protocol/Camera.h"
#include "protocol/CameraPath.h"
#include "protocol/FrameHeader.h"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/json.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <algorithm>
#include <atomic>
#include <functional>
#include <utility>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace glyphcast::tools {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
namespace json = boost::json;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using namespace glyphcast;

using Options = LoadTestOptions;

// One client: connect, welcome, viewport, cameras, acks. All on one io_context thread.
class LoadClient : public std::enable_shared_from_this<LoadClient> {
public:
    LoadClient(asio::io_context& ioc, const Options& options, int index, Clock::time_point measureFrom, Clock::time_point end,
               std::function<void()> finished)
        : finished_(std::move(finished)), options_(options), index_(index), ws_(asio::make_strand(ioc)), timer_(ws_.get_executor()), resolver_(ws_.get_executor()),
          measureFrom_(measureFrom), end_(end), random_(static_cast<unsigned>(index) * 7919u + 1u), player_(index < options.players) {
        result_.player = player_;
    }

    void start() {
        resolver_.async_resolve(options_.host, options_.port, [self = shared_from_this()](beast::error_code ec, tcp::resolver::results_type r) {
            if (ec) return self->fail("resolve: " + ec.message());
            beast::get_lowest_layer(self->ws_).async_connect(r, [self](beast::error_code ec2, const tcp::endpoint&) {
                if (ec2) return self->fail("connect: " + ec2.message());
                beast::get_lowest_layer(self->ws_).socket().set_option(tcp::no_delay(true));
                self->handshake();
            });
        });
    }

    const ClientResult& result() const { return result_; }

private:
    void handshake() {
        beast::get_lowest_layer(ws_).expires_never();
        ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
        ws_.read_message_max(256 << 20);
        std::string target = options_.target;
        if (!options_.token.empty()) target += (target.find('?') == std::string::npos ? "?token=" : "&token=") + options_.token;
        ws_.async_handshake(handshakeResponse_, options_.host + ":" + options_.port, target, [self = shared_from_this()](beast::error_code ec) {
            if (ec) {
                const unsigned status = self->handshakeResponse_.result_int();
                std::string what = "handshake: " + ec.message();
                if (status >= 400) what += " (HTTP " + std::to_string(status) + (status == 401 ? ": a wrong or missing token? --token" : "") + ")";
                return self->fail(what);
            }
            self->send(R"({"type":"hello","client":"glyphcast-loadtest","codecs":[)" + json::serialize(json::string(self->options_.codec)) + R"(,"png"]})");
            self->read();
        });
    }

    void read() {
        ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
            if (ec) {
                if (self->closing_) return;
                if (ec == websocket::error::closed) {
                    const websocket::close_reason& why = self->ws_.reason();
                    std::string what = "the server closed the socket (" + std::to_string(why.code) + (why.reason.empty() ? "" : " " + std::string(why.reason.data(), why.reason.size())) + ")";
                    if (why.code == websocket::close_code::policy_error) what += ": a wrong or missing token? (--token)";
                    if (why.code == websocket::close_code::try_again_later) what += ": the server is full (--max-sessions)";
                    return self->fail(what);
                }
                return self->fail("read: " + ec.message());
            }
            if (self->ws_.got_binary() && self->options_.throttleKbps > 0) return self->throttled();
            if (self->ws_.got_binary()) self->onFrame();
            else self->onText(beast::buffers_to_string(self->buffer_.data()));
            self->buffer_.consume(self->buffer_.size());
            if (!self->closing_) self->read();
        });
    }

    // A frame through the emulated slow link: taken when its bytes would have come through,
    // the socket unread until then (the server's writes back up as they would).
    void throttled() {
        const auto now = Clock::now();
        const auto transfer = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(buffer_.size() * 8.0 / (options_.throttleKbps * 1000.0)));
        linkFree_ = std::max(linkFree_, now) + transfer;
        throttle_.expires_at(linkFree_);
        throttle_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (ec || self->closing_) return;
            self->onFrame();
            self->buffer_.consume(self->buffer_.size());
            self->read();
        });
    }

    void onText(const std::string& text) {
        boost::system::error_code ec;
        const json::value v = json::parse(text, ec);
        if (ec || !v.is_object()) return fail("the server sent text that is not a JSON object");
        const json::object& o = v.as_object();
        const json::string* type = o.contains("type") ? o.at("type").if_string() : nullptr;
        if (!type) return fail("a server message without a type");
        if (*type == "error") {
            const json::value* msg = o.if_contains("message");
            return fail("server error: " + (msg && msg->is_string() ? std::string(msg->as_string()) : text));
        }
        if (*type == "stats") return onStats(o);
        if (*type != "welcome") return;  // pong
        try {
            onWelcome(o);
        } catch (const std::exception& e) {  // a welcome without the fields the protocol names
            fail(std::string("a malformed welcome message: ") + e.what());
        }
    }

    // The server's statistics of a frame it sent (docs/PROTOCOL.md, "stats").
    void onStats(const json::object& o) {
        const auto now = Clock::now();
        if (player_) onPlayerStats(o, now);
        if (now < measureFrom_ || now >= end_) return;
        const json::value* glyphs = o.if_contains("glyphsDrawn");
        const json::value* cells = o.if_contains("cellsVisiblePercent");
        if (!glyphs || !cells || !glyphs->is_number() || !cells->is_number()) return fail("a stats message without glyphsDrawn and cellsVisiblePercent");
        result_.glyphsDrawn.push_back(glyphs->to_number<double>());
        result_.cellsVisiblePercent.push_back(cells->to_number<double>());
        const json::value* budget = o.if_contains("budgetKbps");
        const json::value* link = o.if_contains("linkKbps");
        result_.budgetKbps.push_back(budget && budget->is_number() ? budget->to_number<double>() : 0.0);
        result_.linkKbps.push_back(link && link->is_number() ? link->to_number<double>() : 0.0);
    }

    // A player: the frame of the timestep it asked for came; the next one, when its time is up.
    void onPlayerStats(const json::object& o, Clock::time_point now) {
        const json::value* t = o.if_contains("timestep");
        if (!t || !t->is_number()) return fail("a stats message without timestep");
        if (static_cast<std::uint64_t>(t->to_number<double>()) != wanted_ || stepping_) return;
        if (now >= measureFrom_ && now < end_) {
            ++result_.timestepsShown;
            if (asked_ != Clock::time_point{}) result_.stepMs.push_back(std::chrono::duration<double, std::milli>(now - asked_).count());
        }
        stepping_ = true;
        const auto due = options_.playRate > 0 ? lastStep_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / options_.playRate)) : now;
        timer_.expires_at(std::max(due, now));
        timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (!ec) self->askNext();
        });
    }

    void askNext() {
        if (closing_) return;
        stepping_ = false;
        wanted_ = timesteps_ > 0 ? (wanted_ + 1) % timesteps_ : 0;
        asked_ = lastStep_ = Clock::now();
        send(R"({"type":"settings","timestep":)" + std::to_string(wanted_) + R"(,"playing":true,"playDirection":1,"loop":true})");
    }

    void onWelcome(const json::object& o) {
        const json::array& datasets = o.at("datasets").as_array();
        const std::string shown = options_.dataset.empty() ? std::string(o.at("dataset").as_string()) : options_.dataset;
        bool found = false;
        for (const json::value& d : datasets) {
            if (d.at("name").as_string() != shown) continue;
            const json::array& lo = d.at("bounds").at("lo").as_array();
            const json::array& hi = d.at("bounds").at("hi").as_array();
            for (int i = 0; i < 3; ++i) {
                bounds_.lo[i] = lo[static_cast<std::size_t>(i)].to_number<double>();
                bounds_.hi[i] = hi[static_cast<std::size_t>(i)].to_number<double>();
            }
            found = true;
            timesteps_ = static_cast<std::uint64_t>(d.at("timesteps").to_number<double>());
        }
        if (!found) return fail("the server holds no data set \"" + shown + "\"");
        if (const json::value* r = o.if_contains("renderer"); r && r->is_string()) result_.renderer = r->as_string();
        if (const json::value* e = o.if_contains("engine"); e && e->is_string()) result_.engine = e->as_string();
        send(R"({"type":"viewport","width":)" + std::to_string(options_.width) + R"(,"height":)" + std::to_string(options_.height) + "}");
        std::string settings;
        if (!options_.dataset.empty()) settings += R"(,"dataset":)" + json::serialize(json::string(options_.dataset));
        if (options_.quality) settings += R"(,"interactiveQuality":)" + std::to_string(options_.quality);
        settings += R"(,"codecs":[)" + json::serialize(json::string(options_.codec)) + "]";
        if (options_.maxKbps) settings += R"(,"maxKbps":)" + std::to_string(options_.maxKbps);
        if (!settings.empty()) send(R"({"type":"settings")" + settings + "}");
        started_ = Clock::now();
        if (player_) {  // the camera held at its starting place; the timesteps change
            sendCamera();
            wanted_ = timesteps_;  // askNext() wraps to 0
            askNext();
        } else if (options_.rate > 0) tick();
        else sendCamera();
        scheduleEnd();
    }

    void onFrame() {
        const auto now = Clock::now();
        const auto* bytes = static_cast<const std::uint8_t*>(buffer_.data().data());
        std::string error;
        const auto h = protocol::decodeFrameHeader(std::span(bytes, buffer_.size()), &error);
        if (!h) return fail("bad frame: " + error);
        send(R"({"type":"ack","frame":)" + std::to_string(h->frameId) + "}");
        // The camera this frame shows, and the ones before it that no frame will show.
        double latency = -1;
        while (!sent_.empty() && sent_.front().first <= h->cameraSeq) {
            if (sent_.front().first == h->cameraSeq) latency = std::chrono::duration<double, std::milli>(now - sent_.front().second).count();
            else if (now >= measureFrom_) ++result_.superseded;
            sent_.pop_front();
        }
        if (now >= measureFrom_ && now < end_) {
            ++result_.frames;
            result_.bytes += buffer_.size();
            ++result_.codecs[static_cast<int>(h->codec)];
            if (h->kind == protocol::FrameKind::Interactive) {
                result_.frameBytes.push_back(static_cast<double>(buffer_.size()));
                result_.renderMs.push_back(h->renderMs);
                result_.encodeMs.push_back(h->encodeMs);
                result_.keyFrames += h->keyFrame;
            }
            if (lastFrame_ >= measureFrom_) result_.intervalMs.push_back(std::chrono::duration<double, std::milli>(now - lastFrame_).count());
            if (latency >= 0) {
                result_.latencyMs.push_back(latency);
                result_.overheadMs.push_back(latency - h->renderMs - h->encodeMs);
            }
        }
        lastFrame_ = now;
        if (options_.rate <= 0 && !closing_ && !player_) sendCamera();
    }

    protocol::Camera cameraAt(double t) {
        const glm::dvec3 centre = bounds_.empty() ? glm::dvec3(0.0) : bounds_.centre();
        const double radius = std::max(glm::length(bounds_.hi - bounds_.lo) * 0.5, 1e-6);
        const double distance = radius * 1.05 / std::sin(glm::radians(15.0));
        protocol::Camera c;
        c.target = centre;
        if (options_.pathFile) {  // sampled once, 1024 cameras over the path, looped in time
            const double span = options_.pathFile->duration() - options_.pathFile->startTime();
            if (pathSamples_.empty()) {
                auto all = protocol::samplePath(*options_.pathFile, span > 0 ? 1024 : 1, bounds_, static_cast<double>(options_.width) / options_.height);
                if (auto* e = std::get_if<std::string>(&all)) {
                    fail("--path: " + *e);
                    return c;
                }
                pathSamples_ = std::get<std::vector<protocol::CameraSample>>(all);
            }
            const double u = span > 0 ? std::fmod(t, span) / span : 0.0;
            return pathSamples_[std::min(pathSamples_.size() - 1, static_cast<std::size_t>(u * static_cast<double>(pathSamples_.size() - 1)))].camera;
        }
        if (options_.path == "random") {
            std::normal_distribution<double> step(0.0, 0.05);
            yaw_ += step(random_);
            pitch_ = std::clamp(pitch_ + step(random_), -1.2, 1.2);
        } else if (options_.degreesPerFrame > 0) {
            yaw_ = index_ * 2.399963 + glm::radians(options_.degreesPerFrame) * static_cast<double>(seq_);
            pitch_ = 0.3;
        } else {
            yaw_ = index_ * 2.399963 + glm::radians(30.0) * t;  // golden angle apart
            pitch_ = 0.3;
        }
        c.eye = centre + distance * glm::dvec3(std::cos(pitch_) * std::sin(yaw_), std::sin(pitch_), std::cos(pitch_) * std::cos(yaw_));
        return c;
    }

    void sendCamera() {
        const auto now = Clock::now();
        const protocol::Camera c = cameraAt(player_ ? 0.0 : std::chrono::duration<double>(now - started_).count());
        ++seq_;
        char text[512];
        std::snprintf(text, sizeof text, R"({"type":"camera","seq":%llu,"eye":[%.17g,%.17g,%.17g],"target":[%.17g,%.17g,%.17g],"up":[%.17g,%.17g,%.17g],"fov":%.17g})",
                      static_cast<unsigned long long>(seq_), c.eye.x, c.eye.y, c.eye.z, c.target.x, c.target.y, c.target.z, c.up.x, c.up.y,
                      c.up.z, c.fovYDegrees);
        sent_.emplace_back(seq_, now);
        send(text);
    }

    void tick() {
        if (closing_) return;
        sendCamera();
        next_ = (next_ == Clock::time_point{} ? Clock::now() : next_) +
                std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / options_.rate));
        timer_.expires_at(next_);
        timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (!ec) self->tick();
        });
    }

    void scheduleEnd() {
        endTimer_.emplace(ws_.get_executor());
        endTimer_->expires_at(end_);
        endTimer_->async_wait([self = shared_from_this()](beast::error_code) { self->close(); });
    }

    void close() {
        if (closing_) return;
        closing_ = true;
        result_.seconds = std::chrono::duration<double>(end_ - measureFrom_).count();
        timer_.cancel();
        if (writing_) return;  // closed when the last write finishes
        ws_.async_close(websocket::close_code::normal, [self = shared_from_this()](beast::error_code) { self->done(); });
    }

    void done() {
        if (auto f = std::exchange(finished_, nullptr)) f();
    }

    void send(std::string text) {
        if (closing_) return;
        outbox_.push_back(std::move(text));
        if (!writing_) write();
    }

    void write() {
        writing_ = true;
        ws_.text(true);
        ws_.async_write(asio::buffer(outbox_.front()), [self = shared_from_this()](beast::error_code ec, std::size_t) {
            self->outbox_.pop_front();
            self->writing_ = false;
            if (ec) return self->fail("write: " + ec.message());
            if (self->closing_) {
                self->ws_.async_close(websocket::close_code::normal, [self](beast::error_code) { self->done(); });
                return;
            }
            if (!self->outbox_.empty()) self->write();
        });
    }

    void fail(const std::string& what) {
        ++result_.errors;
        if (result_.firstError.empty()) result_.firstError = what;
        if (!closing_) {
            closing_ = true;
            result_.seconds = std::chrono::duration<double>(end_ - measureFrom_).count();
            timer_.cancel();
            throttle_.cancel();
            if (endTimer_) endTimer_->cancel();
            beast::error_code ignored;
            beast::get_lowest_layer(ws_).socket().close(ignored);
        }
        done();
    }

    std::function<void()> finished_;  // called once, when the client has closed or failed
    const Options& options_;
    int index_;
    websocket::stream<beast::tcp_stream> ws_;
    asio::steady_timer timer_, throttle_{timer_.get_executor()};
    std::optional<asio::steady_timer> endTimer_;
    Clock::time_point linkFree_{};  // the emulated link's: when it has carried what came
    tcp::resolver resolver_;
    beast::flat_buffer buffer_;
    websocket::response_type handshakeResponse_;
    std::deque<std::string> outbox_;
    bool writing_ = false, closing_ = false;
    Clock::time_point measureFrom_, end_, started_, next_{};
    std::deque<std::pair<std::uint64_t, Clock::time_point>> sent_;
    std::uint64_t seq_ = 0;
    protocol::Box3 bounds_;
    double yaw_ = 0, pitch_ = 0.3;
    std::mt19937 random_;
    std::vector<protocol::CameraSample> pathSamples_;
    ClientResult result_;
    Clock::time_point lastFrame_{};
    // A player's:
    bool player_ = false, stepping_ = false;
    std::uint64_t timesteps_ = 1, wanted_ = 0;
    Clock::time_point asked_{}, lastStep_{};
};

} // namespace

double interpolatedPercentile(std::vector<double> v, double p) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const double at = p * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(at));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (v[hi] - v[lo]) * (at - static_cast<double>(lo));
}

Phase runPhase(const LoadTestOptions& options, int clients) {
    asio::io_context ioc;
    const auto start = Clock::now();
    const auto measureFrom = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.warmup));
    const auto end = measureFrom + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.duration));
    // A phase ends when every client has closed or failed (early, when all fail), or at the
    // deadline for clients that hang.
    std::atomic<int> running{clients};
    asio::steady_timer deadline(ioc, end + std::chrono::seconds(5));
    std::vector<std::shared_ptr<LoadClient>> all;
    for (int i = 0; i < clients; ++i) {
        all.push_back(std::make_shared<LoadClient>(ioc, options, i, measureFrom, end, [&] {
            if (--running == 0) asio::post(ioc, [&] { ioc.stop(); });  // Beast's own timers may linger
        }));
        all.back()->start();
    }
    deadline.async_wait([&](beast::error_code ec) {
        if (!ec) ioc.stop();
    });
    std::vector<std::thread> threads;
    const int threadCount = std::clamp(clients / 16, 1, 4);
    for (int i = 1; i < threadCount; ++i) threads.emplace_back([&] { ioc.run(); });
    ioc.run();
    for (auto& t : threads) t.join();

    Phase p;
    p.clients = clients;
    std::vector<double> fps, latency, overhead, glyphs, cells, intervals, viewerLatency, playerRates, steps, frameBytes, renderMs, encodeMs, budgets, links;
    double bytes = 0;
    for (const auto& c : all) {
        ClientResult r = c->result();
        if (r.seconds <= 0) r.seconds = options.duration;
        // Connected and served, but no frame of its own inside the window (a server with more
        // viewers than frames per window): starved, which is a measurement, not an error.
        if (r.frames == 0 && r.errors == 0) ++p.starved;
        fps.push_back(static_cast<double>(r.frames) / r.seconds);
        latency.insert(latency.end(), r.latencyMs.begin(), r.latencyMs.end());
        overhead.insert(overhead.end(), r.overheadMs.begin(), r.overheadMs.end());
        glyphs.insert(glyphs.end(), r.glyphsDrawn.begin(), r.glyphsDrawn.end());
        cells.insert(cells.end(), r.cellsVisiblePercent.begin(), r.cellsVisiblePercent.end());
        bytes += static_cast<double>(r.bytes);
        frameBytes.insert(frameBytes.end(), r.frameBytes.begin(), r.frameBytes.end());
        renderMs.insert(renderMs.end(), r.renderMs.begin(), r.renderMs.end());
        encodeMs.insert(encodeMs.end(), r.encodeMs.begin(), r.encodeMs.end());
        budgets.insert(budgets.end(), r.budgetKbps.begin(), r.budgetKbps.end());
        links.insert(links.end(), r.linkKbps.begin(), r.linkKbps.end());
        p.keyFrames += r.keyFrames;
        p.videoFrames += r.codecs.count(static_cast<int>(protocol::Codec::H264)) ? r.codecs.at(static_cast<int>(protocol::Codec::H264)) : 0;
        p.jpegFrames += r.codecs.count(static_cast<int>(protocol::Codec::Jpeg)) ? r.codecs.at(static_cast<int>(protocol::Codec::Jpeg)) : 0;
        p.frames += r.frames;
        p.superseded += r.superseded;
        p.errors += r.errors;
        if (r.player) {
            ++p.players;
            playerRates.push_back(static_cast<double>(r.timestepsShown) / r.seconds);
            steps.insert(steps.end(), r.stepMs.begin(), r.stepMs.end());
        } else {
            ++p.viewers;
            intervals.insert(intervals.end(), r.intervalMs.begin(), r.intervalMs.end());
            viewerLatency.insert(viewerLatency.end(), r.latencyMs.begin(), r.latencyMs.end());
        }
        p.results.push_back(std::move(r));
    }
    p.fpsPerClientMedian = interpolatedPercentile(fps, 0.5);
    for (double f : fps) p.fpsTotal += f;
    p.latencyP50 = interpolatedPercentile(latency, 0.5);
    p.latencyP95 = interpolatedPercentile(latency, 0.95);
    p.latencyP99 = interpolatedPercentile(latency, 0.99);
    p.overheadP50 = interpolatedPercentile(overhead, 0.5);
    p.glyphsP50 = interpolatedPercentile(glyphs, 0.5);
    p.glyphsP95 = interpolatedPercentile(glyphs, 0.95);
    p.cellsP50 = interpolatedPercentile(cells, 0.5);
    p.cellsP95 = interpolatedPercentile(cells, 0.95);
    p.megabytesPerSecond = bytes / options.duration / 1e6;
    p.bytesPerFrame = frameBytes.empty() ? 0.0 : std::accumulate(frameBytes.begin(), frameBytes.end(), 0.0) / static_cast<double>(frameBytes.size());
    p.renderP50 = interpolatedPercentile(renderMs, 0.5);
    p.encodeP50 = interpolatedPercentile(encodeMs, 0.5);
    p.budgetP50 = interpolatedPercentile(budgets, 0.5);
    p.linkP50 = interpolatedPercentile(links, 0.5);
    p.viewerIntervalP50 = interpolatedPercentile(intervals, 0.5);
    p.viewerIntervalP95 = interpolatedPercentile(intervals, 0.95);
    p.viewerLatencyP95 = interpolatedPercentile(viewerLatency, 0.95);
    p.playerTimestepsPerSecond = interpolatedPercentile(playerRates, 0.5);
    p.playerStepP50 = interpolatedPercentile(steps, 0.5);
    p.playerStepP95 = interpolatedPercentile(steps, 0.95);
    return p;
}

} // namespace glyphcast::tools