#pragma once

// A session of a RenderService without the network, for service tests: frames counted, text
// parsed, stats acknowledged as they come.

#include "protocol/Messages.h"
#include "server/service/RenderService.h"

#include <boost/json.hpp>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

namespace glyphcast::test {

// One session's messages: frames (counted) and text (parsed), acknowledged as they come. The
// sinks hold the inbox, not the viewer: the render thread may still call them for a frame under
// way after the session closed.
class Viewer {
public:
    Viewer(service::RenderService& service) : service_(service), inbox_(std::make_shared<Inbox>()) {
        id_ = *service.openSession(
            [inbox = inbox_](std::shared_ptr<const std::string> message) {
                std::lock_guard lock(inbox->mutex);
                ++inbox->frames;
                inbox->messages.push_back(std::move(message));
                if (inbox->messages.size() > 64) inbox->messages.pop_front();
            },
            [inbox = inbox_](std::string text) {
                {
                    std::lock_guard lock(inbox->mutex);
                    inbox->texts.push_back(boost::json::parse(text).as_object());
                }
                inbox->cv.notify_all();
            });
    }
    ~Viewer() { service_.closeSession(id_); }

    void look(double angle) {
        protocol::CameraUpdate c;
        c.seq = ++seq_;
        c.camera.target = {20, 10, 20};
        c.camera.eye = {20 + 60 * std::sin(angle), 10, 20 + 60 * std::cos(angle)};
        c.camera.fovYDegrees = 40;
        apply(c);
    }
    void show(const protocol::Camera& camera) {
        protocol::CameraUpdate c;
        c.seq = ++seq_;
        c.camera = camera;
        apply(c);
    }
    void apply(const protocol::ClientMessage& m) {
        const auto refused = service_.apply(id_, m);
        ASSERT_FALSE(refused) << refused->message;
    }
    void start() {
        apply(protocol::Viewport{64, 64, 1.0});
        look(0);
    }
    // The next text message of `type` (others before it are dropped; stats are acknowledged).
    std::optional<boost::json::object> next(const std::string& type, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
        Inbox& in = *inbox_;
        std::unique_lock lock(in.mutex);
        const auto until = std::chrono::steady_clock::now() + timeout;
        for (;;) {
            while (!in.texts.empty()) {
                boost::json::object o = std::move(in.texts.front());
                in.texts.pop_front();
                if (o.at("type").as_string() == "stats") {
                    lock.unlock();
                    service_.apply(id_, protocol::Ack{static_cast<std::uint64_t>(o.at("frame").to_number<double>())});
                    lock.lock();
                }
                if (o.at("type").as_string() == type) return o;
            }
            if (in.cv.wait_until(lock, until) == std::cv_status::timeout && in.texts.empty()) return std::nullopt;
        }
    }

    // The frame messages received since the last call (the latest 64 at most), oldest first.
    std::deque<std::shared_ptr<const std::string>> takeFrames() {
        std::lock_guard lock(inbox_->mutex);
        return std::exchange(inbox_->messages, {});
    }

private:
    struct Inbox {
        std::mutex mutex;
        std::condition_variable cv;
        std::deque<boost::json::object> texts;
        std::size_t frames = 0;
        std::deque<std::shared_ptr<const std::string>> messages;
    };
    service::RenderService& service_;
    std::shared_ptr<Inbox> inbox_;
    std::uint64_t id_ = 0, seq_ = 0;
};

} // namespace glyphcast::test
