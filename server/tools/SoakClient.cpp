// glyphcast-soak's clients (Soak.h), on Beast: each slot lives one life after another, a role
// picked at random each time, until the soak ends.

#include "server/tools/Soak.h"

#include "protocol/FrameHeader.h"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>
#include <random>
#include <thread>
#include <vector>

namespace glyphcast::tools {

const char* soakRoleName(SoakRole role) {
    switch (role) {
    case SoakRole::Viewer: return "viewer";
    case SoakRole::Switcher: return "switcher";
    case SoakRole::Prankster: return "bad messages";
    case SoakRole::SlowReader: return "slow reader";
    case SoakRole::NeverReader: return "never reads";
    case SoakRole::Ghost: return "goes silent";
    case SoakRole::Dropper: return "drops the connection";
    }
    return "?";
}

void SoakTally::add(std::map<std::string, std::uint64_t>& map, const std::string& kind) {
    std::lock_guard lock(mutex_);
    ++map[kind];
}

void SoakTally::unexpected(const std::string& kind, const std::string& detail) {
    std::lock_guard lock(mutex_);
    ++unexpected_[kind];
    if (firstUnexpected_.empty()) firstUnexpected_ = kind + ": " + detail;
}

std::map<std::string, std::uint64_t> SoakTally::expectedKinds() const {
    std::lock_guard lock(mutex_);
    return expected_;
}

std::map<std::string, std::uint64_t> SoakTally::unexpectedKinds() const {
    std::lock_guard lock(mutex_);
    return unexpected_;
}

std::uint64_t SoakTally::unexpectedTotal() const {
    std::lock_guard lock(mutex_);
    std::uint64_t n = 0;
    for (const auto& [kind, count] : unexpected_) n += count;
    return n;
}

std::string SoakTally::firstUnexpected() const {
    std::lock_guard lock(mutex_);
    return firstUnexpected_;
}

namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
namespace json = boost::json;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

constexpr double kStallSeconds = 30;  // a reading viewer that moves gets a frame within this

// A bad message and how the server must answer it: with an error message (the socket stays
// open), or, for one past the size limit, by closing with "message too big".
struct BadMessage {
    std::string text;
    bool binary = false, closes = false;
};

const std::vector<BadMessage>& badMessages() {
    static const std::vector<BadMessage> all = [] {
        std::vector<BadMessage> v = {
            {"this is not JSON"},
            {"[1,2,3]"},
            {R"({"type":"warp","factor":9})"},
            {R"({"type":"ping","t":1,"extra":true})"},
            {R"({"type":"camera","seq":1,"eye":[1e999,0,0],"target":[0,0,0]})"},
            {R"({"type":"camera","seq":1,"eye":[1e31,0,0],"target":[0,0,0]})"},
            {R"({"type":"camera","seq":1,"eye":[1,2,3],"target":[1,2,3]})"},
            {R"({"type":"camera","seq":1,"eye":[0,0,5],"target":[0,0,0],"up":[0,0,1e-31]})"},
            {R"({"type":"camera","seq":-4,"eye":[0,0,5],"target":[0,0,0]})"},
            {R"({"type":"camera","seq":1,"eye":[0,0,5],"target":[0,0,0],"fov":180})"},
            {R"({"type":"viewport","width":100000,"height":16})"},
            {R"({"type":"settings","dataset":"no-such-data-set"})"},
            {R"({"type":"settings","timestep":1000000000})"},
            {R"({"type":"settings","colourBy":"no-such-column"})"},
            {R"({"type":"settings","culling":"sometimes"})"},
            {"\x01\x02\x03 binary", true},
        };
        v.push_back({std::string(70 * 1024, ' ') + "{}", false, true});
        return v;
    }();
    return all;
}

struct DataSet {
    std::string name;
    std::uint64_t timesteps = 1;
    std::array<double, 3> lo{}, hi{};
};

// One connection: one life of one role.
class Life : public std::enable_shared_from_this<Life> {
public:
    Life(asio::io_context& ioc, const SoakOptions& options, SoakTally& tally, const tcp::resolver::results_type& endpoints, SoakRole role,
         unsigned seed, std::function<void()> ended)
        : options_(options), tally_(tally), endpoints_(endpoints), role_(role), random_(seed), ended_(std::move(ended)),
          ws_(asio::make_strand(ioc)), cameraTimer_(ws_.get_executor()), lifeTimer_(ws_.get_executor()),
          actionTimer_(ws_.get_executor()), pauseTimer_(ws_.get_executor()) {}

    // Any thread: everything a life does happens on its strand.
    void start() {
        asio::post(ws_.get_executor(), [self = shared_from_this()] { self->begin(); });
    }

    // The soak is over (any thread).
    void leaveSoon() {
        asio::post(ws_.get_executor(), [self = shared_from_this()] { self->leave(); });
    }

private:
    void begin() {
        ++tally_.lives[static_cast<int>(role_)];
        ++tally_.connections;
        beast::get_lowest_layer(ws_).expires_after(std::chrono::seconds(10));
        beast::get_lowest_layer(ws_).async_connect(endpoints_, [self = shared_from_this()](beast::error_code ec, const tcp::endpoint&) {
            if (ec) return self->failed("connect", ec.message());
            if (self->leaving_) return self->drop();
            self->handshake();
        });
        lifeTimer_.expires_after(seconds(std::uniform_real_distribution<double>(options_.minLife, options_.maxLife)(random_)));
        lifeTimer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (!ec) self->leave();
        });
    }

    static Clock::duration seconds(double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); }
    bool reads() const { return role_ != SoakRole::NeverReader; }
    bool moving() const { return role_ != SoakRole::Ghost; }
    bool stallWatched() const { return role_ == SoakRole::Viewer || role_ == SoakRole::Switcher || role_ == SoakRole::Prankster || role_ == SoakRole::Dropper; }

    void handshake() {
        beast::get_lowest_layer(ws_).expires_never();
        beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true));
        ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
        ws_.read_message_max(256 << 20);
        std::string target = options_.target;
        if (!options_.token.empty()) target += (target.find('?') == std::string::npos ? "?token=" : "&token=") + options_.token;
        ws_.async_handshake(options_.host + ":" + options_.port, target, [self = shared_from_this()](beast::error_code ec) {
            if (ec) return self->failed("handshake", ec.message());
            if (self->leaving_) return self->drop();
            self->open_ = true;
            ++self->tally_.connected;
            self->send(R"({"type":"hello","client":"glyphcast-soak","codecs":["jpeg","png"]})");
            if (self->reads()) self->read();
            else self->welcomeBlind();
        });
    }

    void read() {
        ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->onRead(ec); });
    }

    void onRead(beast::error_code ec) {
        if (ec) return onReadError(ec);
        if (ws_.got_binary()) {
            const auto* bytes = static_cast<const std::uint8_t*>(buffer_.data().data());
            std::string error;
            const auto header = protocol::decodeFrameHeader(std::span(bytes, buffer_.size()), &error);
            const std::size_t size = buffer_.size();
            buffer_.consume(size);
            if (!header) return failed("bad frame", error);
            ++tally_.frames;
            tally_.bytes += size;
            lastFrame_ = Clock::now();
            const std::string ack = R"({"type":"ack","frame":)" + std::to_string(header->frameId) + "}";
            if (role_ == SoakRole::SlowReader) {  // nothing read, nothing acknowledged for a while
                pauseTimer_.expires_after(seconds(std::uniform_real_distribution<double>(0.5, 4.0)(random_)));
                pauseTimer_.async_wait([self = shared_from_this(), ack](beast::error_code e) {
                    if (e || self->leaving_) return;
                    self->send(ack);
                    self->read();
                });
                return;
            }
            send(ack);
        } else {
            const std::string text = beast::buffers_to_string(buffer_.data());
            buffer_.consume(buffer_.size());
            onText(text);
            if (role_ == SoakRole::Ghost && welcomed_) return;  // silent from now on
        }
        if (!leaving_) read();
    }

    void onReadError(beast::error_code ec) {
        if (leaving_) return;
        if (expectClose_ && ec != websocket::error::closed) return closedForTheBigMessage();
        if (ec == websocket::error::closed) {
            const websocket::close_reason& why = ws_.reason();
            const std::string reason(why.reason.data(), why.reason.size());
            if (why.code == websocket::close_code::try_again_later) {
                tally_.expected("refused: server full (1013)");
                return finish();
            }
            if (why.code == websocket::close_code::too_big && expectClose_) return closedForTheBigMessage();
            return failed("closed by the server (" + std::to_string(why.code) + ")", reason);
        }
        failed("read", ec.message());
    }

    // The server fails the connection on a message past its limit: a close frame (1009), or,
    // while the rest of the message is still arriving, a reset.
    void closedForTheBigMessage() {
        tally_.expected("closed: a message past the size limit");
        stopActing();
        drop();
    }

    void onText(const std::string& text) {
        boost::system::error_code ec;
        const json::value v = json::parse(text, ec);
        const json::object* o = ec ? nullptr : v.if_object();
        const json::string* type = o && o->contains("type") ? o->at("type").if_string() : nullptr;
        if (!type) return failed("malformed server text", text.substr(0, 200));
        if (*type == "error") {
            const json::value* code = o->if_contains("code");
            const std::string c = code && code->is_string() ? std::string(code->as_string()) : "?";
            if (c == "unavailable" && !welcomed_) return;  // "server full" comes before the 1013 close
            if (expectedErrors_ > 0) {
                --expectedErrors_;
                tally_.expected("answered: " + c);
            } else {
                const json::value* message = o->if_contains("message");
                tally_.unexpected("error on a good message: " + c, message && message->is_string() ? std::string(message->as_string()) : text);
            }
            return;
        }
        if (*type == "welcome" && !welcomed_) onWelcome(*o);
    }

    void onWelcome(const json::object& o) {
        welcomed_ = true;
        lastFrame_ = Clock::now();
        try {
            for (const json::value& d : o.at("datasets").as_array()) {
                DataSet set;
                set.name = std::string(d.at("name").as_string());
                set.timesteps = std::max<std::uint64_t>(1, d.at("timesteps").to_number<std::uint64_t>());
                for (std::size_t i = 0; i < 3; ++i) {
                    set.lo[i] = d.at("bounds").at("lo").as_array()[i].to_number<double>();
                    set.hi[i] = d.at("bounds").at("hi").as_array()[i].to_number<double>();
                }
                if (set.name == o.at("dataset").as_string()) shown_ = datasets_.size();
                datasets_.push_back(std::move(set));
            }
        } catch (const std::exception& e) {
            return failed("malformed welcome", e.what());
        }
        if (datasets_.empty()) return failed("malformed welcome", "no data sets");
        send(R"({"type":"viewport","width":)" + std::to_string(options_.width) + R"(,"height":)" + std::to_string(options_.height) + "}");
        if (!moving()) return;
        tick();
        if (role_ == SoakRole::Switcher || role_ == SoakRole::Prankster) act();
    }

    // A client that never reads learns nothing from the server: it views the origin from afar.
    void welcomeBlind() {
        DataSet origin;
        origin.lo = {-50, -50, -50};
        origin.hi = {50, 50, 50};
        datasets_.push_back(origin);
        send(R"({"type":"viewport","width":)" + std::to_string(options_.width) + R"(,"height":)" + std::to_string(options_.height) + "}");
        tick();
    }

    void tick() {
        if (leaving_) return;
        const auto now = Clock::now();
        if (stallWatched() && !stallReported_ && now - lastFrame_ > seconds(kStallSeconds)) {
            stallReported_ = true;
            tally_.unexpected("stalled: a moving viewer got no frame for 30 s", soakRoleName(role_));
        }
        const DataSet& d = datasets_[shown_];
        double centre[3], radius = 0;
        for (int i = 0; i < 3; ++i) {
            centre[i] = 0.5 * (d.lo[i] + d.hi[i]);
            radius += (d.hi[i] - d.lo[i]) * (d.hi[i] - d.lo[i]);
        }
        radius = std::max(0.5 * std::sqrt(radius), 1e-3);
        angle_ += 0.5 / options_.cameraRate;  // half a radian a second
        const double distance = 4.0 * radius;
        char text[512];
        std::snprintf(text, sizeof text, R"({"type":"camera","seq":%llu,"eye":[%.9g,%.9g,%.9g],"target":[%.9g,%.9g,%.9g]})",
                      static_cast<unsigned long long>(++seq_), centre[0] + distance * std::sin(angle_), centre[1] + 0.3 * distance,
                      centre[2] + distance * std::cos(angle_), centre[0], centre[1], centre[2]);
        send(text);
        cameraTimer_.expires_after(seconds(1.0 / options_.cameraRate));
        cameraTimer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (!ec) self->tick();
        });
    }

    // A switcher's data set and timestep change, or a prankster's bad message.
    void act() {
        if (leaving_) return;
        if (role_ == SoakRole::Switcher) {
            shown_ = std::uniform_int_distribution<std::size_t>(0, datasets_.size() - 1)(random_);
            const DataSet& d = datasets_[shown_];
            const auto step = std::uniform_int_distribution<std::uint64_t>(0, d.timesteps - 1)(random_);
            send(R"({"type":"settings","dataset":)" + json::serialize(json::string(d.name)) + R"(,"timestep":)" + std::to_string(step) + "}");
        } else {
            const auto& all = badMessages();
            const BadMessage& bad = all[std::uniform_int_distribution<std::size_t>(0, all.size() - 1)(random_)];
            if (bad.closes) expectClose_ = true;
            else ++expectedErrors_;
            send(bad.text, bad.binary);
            if (bad.closes) return;  // the server closes this socket
        }
        actionTimer_.expires_after(seconds(std::uniform_real_distribution<double>(0.5, 2.5)(random_)));
        actionTimer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (!ec) self->act();
        });
    }

    void send(std::string text, bool binary = false) {
        if (leaving_ || !open_) return;
        if (role_ == SoakRole::Ghost && welcomed_) return;
        outbox_.emplace_back(std::move(text), binary);
        if (!writing_) write();
    }

    void write() {
        writing_ = true;
        ws_.binary(outbox_.front().second);
        ws_.async_write(asio::buffer(outbox_.front().first), [self = shared_from_this()](beast::error_code ec, std::size_t) {
            self->outbox_.pop_front();
            self->writing_ = false;
            if (self->leaving_) return self->closeNow();
            if (ec && self->expectClose_) return self->closedForTheBigMessage();
            if (ec) return self->failed("write", ec.message());
            if (!self->outbox_.empty()) self->write();
        });
    }

    // No more cameras, actions, pauses or life deadline; what is still in flight sees leaving_.
    void stopActing() {
        leaving_ = true;
        cameraTimer_.cancel();
        actionTimer_.cancel();
        pauseTimer_.cancel();
        lifeTimer_.cancel();
    }

    // The end of this life: as the role leaves.
    void leave() {
        if (leaving_) return;
        stopActing();
        if (!open_) return drop();  // still connecting: the handshake's handler ends it
        if (role_ == SoakRole::NeverReader || role_ == SoakRole::Ghost || role_ == SoakRole::Dropper) return drop();
        if (!writing_) closeNow();
    }

    void closeNow() {
        if (closing_) return;
        closing_ = true;
        if (role_ == SoakRole::NeverReader || role_ == SoakRole::Ghost || role_ == SoakRole::Dropper) return drop();
        // A close the server does not answer in 5 s is a failure.
        lifeTimer_.expires_after(std::chrono::seconds(5));
        lifeTimer_.async_wait([self = shared_from_this()](beast::error_code ec) {
            if (ec || self->finished_) return;
            self->tally_.unexpected("close not answered in 5 s", soakRoleName(self->role_));
            self->drop();
        });
        ws_.async_close(websocket::close_code::normal, [self = shared_from_this()](beast::error_code) {
            self->lifeTimer_.cancel();
            self->finish();
        });
    }

    // Leaves without a close: a reset, as a crashed browser or a cut tunnel does.
    void drop() {
        beast::error_code ignored;
        auto& socket = beast::get_lowest_layer(ws_).socket();
        if (socket.is_open()) {
            socket.set_option(asio::socket_base::linger(true, 0), ignored);
            socket.close(ignored);
        }
        finish();
    }

    void failed(const std::string& kind, const std::string& detail) {
        if (!leaving_) tally_.unexpected(kind, detail + " (" + soakRoleName(role_) + ")");
        stopActing();
        drop();
    }

    void finish() {
        if (finished_) return;
        finished_ = true;
        if (open_) --tally_.connected;
        beast::get_lowest_layer(ws_).cancel();
        if (auto f = std::exchange(ended_, nullptr)) f();
    }

    const SoakOptions& options_;
    SoakTally& tally_;
    const tcp::resolver::results_type& endpoints_;
    SoakRole role_;
    std::mt19937 random_;
    std::function<void()> ended_;
    websocket::stream<beast::tcp_stream> ws_;
    asio::steady_timer cameraTimer_, lifeTimer_, actionTimer_, pauseTimer_;
    beast::flat_buffer buffer_;
    std::deque<std::pair<std::string, bool>> outbox_;
    std::vector<DataSet> datasets_;
    std::size_t shown_ = 0;
    double angle_ = 0;
    std::uint64_t seq_ = 0;
    int expectedErrors_ = 0;
    bool expectClose_ = false, open_ = false, welcomed_ = false, writing_ = false, leaving_ = false, closing_ = false, finished_ = false,
         stallReported_ = false;
    Clock::time_point lastFrame_ = Clock::now();
};

// One of the N clients: a life, a pause, another life, until the soak ends.
class Slot : public std::enable_shared_from_this<Slot> {
public:
    Slot(asio::io_context& ioc, const SoakOptions& options, SoakTally& tally, const tcp::resolver::results_type& endpoints, unsigned seed,
         std::atomic<bool>& stopping, std::atomic<int>& running)
        : ioc_(ioc), options_(options), tally_(tally), endpoints_(endpoints), random_(seed), stopping_(stopping), running_(running),
          pause_(asio::make_strand(ioc)) {}

    // On the slot's strand (its pause timer's executor).
    void next() {
        if (stopping_) {
            --running_;
            return;
        }
        // Weights: most clients view and move; the rest break the rules.
        static constexpr std::array<int, kSoakRoles> weights = {30, 20, 15, 10, 8, 7, 10};
        std::discrete_distribution<int> pick(weights.begin(), weights.end());
        const auto role = static_cast<SoakRole>(pick(random_));
        auto life = std::make_shared<Life>(ioc_, options_, tally_, endpoints_, role, static_cast<unsigned>(random_()), [self = shared_from_this()] {
            asio::post(self->pause_.get_executor(), [self] {
                self->pause_.expires_after(std::chrono::milliseconds(std::uniform_int_distribution<int>(200, 2000)(self->random_)));
                self->pause_.async_wait([self](beast::error_code) { self->next(); });
            });
        });
        {
            std::lock_guard lock(mutex_);
            life_ = life;
        }
        life->start();
    }

    void startAfter(Clock::duration delay) {
        pause_.expires_after(delay);
        pause_.async_wait([self = shared_from_this()](beast::error_code) { self->next(); });
    }

    void leaveSoon() {
        std::shared_ptr<Life> life;
        {
            std::lock_guard lock(mutex_);
            life = life_.lock();
        }
        if (life) life->leaveSoon();
        asio::post(pause_.get_executor(), [self = shared_from_this()] { self->pause_.cancel(); });
    }

private:
    asio::io_context& ioc_;
    const SoakOptions& options_;
    SoakTally& tally_;
    const tcp::resolver::results_type& endpoints_;
    std::mt19937 random_;
    std::atomic<bool>& stopping_;
    std::atomic<int>& running_;
    asio::steady_timer pause_;
    std::mutex mutex_;
    std::weak_ptr<Life> life_;
};

} // namespace

void runSoak(const SoakOptions& options, SoakTally& tally, const std::function<bool()>& stop) {
    asio::io_context ioc;
    tcp::resolver resolver(ioc);
    const tcp::resolver::results_type endpoints = resolver.resolve(options.host, options.port);
    std::atomic<bool> stopping{false};
    std::atomic<int> running{options.clients};
    std::vector<std::shared_ptr<Slot>> slots;
    std::mt19937 seeds(options.seed);
    auto work = asio::make_work_guard(ioc);
    for (int i = 0; i < options.clients; ++i) {
        slots.push_back(std::make_shared<Slot>(ioc, options, tally, endpoints, static_cast<unsigned>(seeds()), stopping, running));
        // Arrivals spread over the first two seconds, not one burst.
        slots.back()->startAfter(std::chrono::milliseconds(2000 * i / std::max(1, options.clients)));
    }
    std::vector<std::thread> threads;
    for (int i = 0; i < 2; ++i) threads.emplace_back([&] { ioc.run(); });
    while (!stop()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    stopping = true;
    for (auto& slot : slots) slot->leaveSoon();
    const auto deadline = Clock::now() + std::chrono::seconds(15);
    while (running > 0 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    work.reset();
    ioc.stop();
    for (auto& t : threads) t.join();
}

} // namespace glyphcast::tools
