#include "server/ranks/ShareLoads.h"

#include <boost/json.hpp>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace glyphcast::ranks {
namespace json = boost::json;
namespace {

constexpr int kAskTag = 73;
// Parts the other ranks hold for their caches: the timestep shown and those rank 0 prefetches
// (service::kPrefetchAhead) fit; an older one is dropped, and asked for again if it is wanted.
constexpr std::size_t kHeld = 8;
// How long a rank's cache waits for rank 0 to order a timestep before it asks for it: rank 0's
// own load of what its frame will show starts at once; a timestep not ordered by then is one
// this rank dropped.
constexpr auto kAskAfter = std::chrono::milliseconds(1000);

json::object optionsJson(const data::LoadOptions& o) {
    json::object j{{"colourBy", o.colourBy},
                   {"perParticleRadius", o.perParticleRadius},
                   {"perParticleColour", o.perParticleColour},
                   {"threads", o.threads},
                   {"keepKeys", o.keepKeys}};
    if (o.radius) j["radius"] = *o.radius;
    return j;
}

data::LoadOptions readOptions(const json::object& j) {
    data::LoadOptions o;
    o.colourBy = std::string(j.at("colourBy").as_string());
    o.perParticleRadius = j.at("perParticleRadius").as_bool();
    o.perParticleColour = j.at("perParticleColour").as_bool();
    o.threads = j.at("threads").to_number<unsigned>();
    o.keepKeys = j.at("keepKeys").as_bool();
    if (const json::value* r = j.if_contains("radius")) o.radius = static_cast<float>(r->to_number<double>());
    return o;
}

std::string describeLoad(std::size_t dataset, std::size_t frame, const data::LoadOptions& options) {
    return json::serialize(json::object{{"dataset", dataset}, {"frame", frame}, {"options", optionsJson(options)}});
}

} // namespace

// A data set's source on ranks: each timestep, this rank's region of it, loaded with every rank.
class ShareLoads::Source : public data::ParticleSource {
public:
    Source(ShareLoads& loads, std::unique_ptr<data::ParticleSource> inner, std::size_t index) : loads_(loads), inner_(std::move(inner)), index_(index) {}
    std::string name() const override { return inner_->name(); }
    std::string format() const override { return inner_->format(); }
    std::size_t frameCount() const override { return inner_->frameCount(); }
    std::vector<std::string> attributeNames() const override { return inner_->attributeNames(); }
    data::ParticleSet loadFrame(std::size_t frame, const data::LoadOptions& options) override { return loads_.load(index_, frame, options); }
    data::FrameLabel frameLabel(std::size_t frame) const override { return inner_->frameLabel(frame); }
    std::size_t refresh() override {
        // Not beside a load the load thread is carrying out of this source.
        std::lock_guard lock(loads_.sourceMutex_);
        return inner_->refresh();
    }
    bool followable() const override { return inner_->followable(); }
    data::ParticleSource& inner() { return *inner_; }

private:
    ShareLoads& loads_;
    std::unique_ptr<data::ParticleSource> inner_;
    std::size_t index_;
};

ShareLoads::ShareLoads(dist::Ranks& ranks, std::function<void(const std::string&)> log) : ranks_(ranks), log_(std::move(log)) {
    if (ranks.threadLevel() < MPI_THREAD_MULTIPLE) throw std::logic_error("ShareLoads needs MPI_THREAD_MULTIPLE");
    MPI_Comm_dup(ranks.comm(), &comm_);
    thread_ = std::thread([this] { ranks_.rank() == 0 ? rootLoop() : workerLoop(); });
}

ShareLoads::~ShareLoads() {
    if (ranks_.rank() == 0) stop();
    if (thread_.joinable()) thread_.join();  // the other ranks: until rank 0's stop reaches them
    MPI_Comm_free(&comm_);
}

void ShareLoads::stop() {
    if (ranks_.rank() != 0) return;
    {
        std::lock_guard lock(mutex_);
        stopped_ = true;
    }
    changed_.notify_all();
    if (thread_.joinable()) thread_.join();
}

std::unique_ptr<data::ParticleSource> ShareLoads::wrap(std::unique_ptr<data::ParticleSource> inner) {
    std::lock_guard lock(mutex_);
    auto source = std::make_unique<Source>(*this, std::move(inner), sources_.size());
    sources_.push_back(source.get());
    partitions_.emplace_back();
    changed_.notify_all();
    return source;
}

data::ParticleSet ShareLoads::load(std::size_t dataset, std::size_t frame, const data::LoadOptions& options) {
    std::unique_lock lock(mutex_);
    const Key key{dataset, frame, options.colourBy};
    auto result = [](Part&& p) -> data::ParticleSet {
        if (auto* e = std::get_if<data::DataError>(&p)) throw *e;
        return std::get<data::ParticleSet>(std::move(p));
    };
    if (ranks_.rank() == 0) {
        // An order for every rank, carried out by the load thread; rank 0's part comes back.
        if (stopped_) throw std::runtime_error("the ranks are stopping: no more loads");
        auto out = std::make_shared<std::optional<Part>>();
        queue_.push_back(Request{dataset, frame, options, false, out});
        changed_.notify_all();
        changed_.wait(lock, [&] { return out->has_value(); });
        return result(std::move(**out));
    }
    // Another rank: the part rank 0's order left here, or ask for one.
    const auto askAt = std::chrono::steady_clock::now() + kAskAfter;
    bool asked = false;
    for (;;) {
        if (auto it = held_.find(key); it != held_.end()) {
            Part p = std::move(it->second.second);
            held_.erase(it);
            return result(std::move(p));
        }
        if (stopped_) throw std::runtime_error("the ranks stopped");
        if (!asked && loading_ != key && std::chrono::steady_clock::now() >= askAt) {
            const std::string ask = describeLoad(dataset, frame, options);
            asked = true;
            lock.unlock();
            if (log_)
                log_("rank " + std::to_string(ranks_.rank()) + ": timestep " + std::to_string(frame) + " of data set " + std::to_string(dataset) +
                     " is not held here; asking rank 0 to load it again");
            MPI_Send(ask.data(), static_cast<int>(ask.size()), MPI_CHAR, 0, kAskTag, comm_);
            lock.lock();
            continue;
        }
        changed_.wait_for(lock, std::chrono::milliseconds(20));
    }
}

ShareLoads::Part ShareLoads::carryOut(std::size_t dataset, std::size_t frame, const data::LoadOptions& options) {
    data::ParticleSource* source = nullptr;
    std::optional<dist::Partition>* partition = nullptr;
    {
        // A rank may get the order before its own cache has opened the data set.
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [&] { return sources_.size() > dataset; });
        source = &sources_[dataset]->inner();
        partition = &partitions_[dataset];
    }
    std::lock_guard reading(sourceMutex_);
    const std::string name = source->name();  // the source is not touched once rank 0 may be done
    try {
        data::ParticleSet set = dist::loadShares(*source, frame, options, comm_);
        if (set.whole->particles > 0) {
            // The regions come from the first timestep loaded and stay: a particle that moves
            // across one changes rank with the next timestep.
            if (!*partition)
                *partition = dist::balancedPartition(dist::reduceCentreBounds(set, comm_), ranks_.size(), dist::binCounter(set, comm_));
            dist::exchangeParticles(set, **partition, comm_);
        }
        return set;
    } catch (const data::DataError& e) {
        return e;  // every rank has the same (loadShares agrees on failures)
    } catch (const std::exception& e) {
        return data::DataError(name, "", e.what());
    }
}

void ShareLoads::rootLoop() {
    for (;;) {
        std::optional<Request> next;
        // Another rank's ask first (its cache waits for it), then rank 0's own.
        int asked = 0;
        MPI_Status status;
        MPI_Iprobe(MPI_ANY_SOURCE, kAskTag, comm_, &asked, &status);
        if (asked) {
            int n = 0;
            MPI_Get_count(&status, MPI_CHAR, &n);
            std::string text(static_cast<std::size_t>(n), '\0');
            MPI_Recv(text.data(), n, MPI_CHAR, status.MPI_SOURCE, kAskTag, comm_, MPI_STATUS_IGNORE);
            const json::object o = json::parse(text).as_object();
            Request r;
            r.dataset = o.at("dataset").to_number<std::size_t>();
            r.frame = o.at("frame").to_number<std::size_t>();
            r.options = readOptions(o.at("options").as_object());
            r.remote = true;
            std::lock_guard lock(mutex_);
            // Rank 0's own order of the same timestep, waiting, serves the asking rank as well.
            const bool queued = std::any_of(queue_.begin(), queue_.end(), [&](const Request& q) {
                return q.dataset == r.dataset && q.frame == r.frame && q.options.colourBy == r.options.colourBy;
            });
            if (!queued && !stopped_) next = std::move(r);
        }
        if (!next) {
            std::unique_lock lock(mutex_);
            if (queue_.empty()) {
                if (stopped_) break;
                changed_.wait_for(lock, std::chrono::milliseconds(2));
                continue;
            }
            next = std::move(queue_.front());
            queue_.pop_front();
        }
        std::string order = json::serialize(json::object{{"op", "load"}, {"load", json::parse(describeLoad(next->dataset, next->frame, next->options))}});
        dist::broadcastText(order, comm_);
        Part part = carryOut(next->dataset, next->frame, next->options);
        std::lock_guard lock(mutex_);
        ++order_;
        if (!next->remote) *next->out = std::move(part);
        changed_.notify_all();
    }
    std::string stop = R"({"op":"stop"})";
    dist::broadcastText(stop, comm_);
}

void ShareLoads::workerLoop() {
    for (;;) {
        std::string text;
        dist::broadcastText(text, comm_);
        const json::object o = json::parse(text).as_object();
        if (o.at("op").as_string() == "stop") break;
        const json::object& load = o.at("load").as_object();
        const std::size_t dataset = load.at("dataset").to_number<std::size_t>(), frame = load.at("frame").to_number<std::size_t>();
        const data::LoadOptions options = readOptions(load.at("options").as_object());
        const Key key{dataset, frame, options.colourBy};
        {
            std::lock_guard lock(mutex_);
            loading_ = key;
        }
        Part part = carryOut(dataset, frame, options);
        std::lock_guard lock(mutex_);
        loading_.reset();
        ++order_;
        held_.insert_or_assign(key, std::make_pair(order_, std::move(part)));
        while (held_.size() > kHeld) {
            auto oldest = held_.begin();
            for (auto it = held_.begin(); it != held_.end(); ++it)
                if (it->second.first < oldest->second.first) oldest = it;
            held_.erase(oldest);
        }
        changed_.notify_all();
    }
    std::lock_guard lock(mutex_);
    stopped_ = true;
    changed_.notify_all();
}

} // namespace glyphcast::ranks
