#include "server/ranks/RankServer.h"
#include "server/ranks/ShareLoads.h"

#include "renderer/dist/RegionSource.h"
#include "renderer/gl/EglContext.h"
#include "server/service/RendererPool.h"
#include "server/service/TimestepCache.h"

#include <boost/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <csignal>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <thread>

namespace glyphcast::ranks {
namespace json = boost::json;
namespace {

constexpr int kDescribeTag = 71;
constexpr std::size_t kTimesKept = 2000;

using dist::broadcastText;

json::array vec(const glm::dvec3& v) { return json::array{v.x, v.y, v.z}; }
glm::dvec3 readVec(const json::value& v) {
    const json::array& a = v.as_array();
    return {a.at(0).to_number<double>(), a.at(1).to_number<double>(), a.at(2).to_number<double>()};
}

// Doubles go through JSON and back exactly (Boost.JSON writes the shortest round trip), so every
// rank draws with the very camera and settings rank 0 does.
json::object settingsJson(const gl::FrameSettings& s) {
    json::array hidden;
    for (std::uint32_t w : s.hiddenTypes) hidden.push_back(w);
    json::object clip;
    if (s.clip.slab) clip["slab"] = json::array{s.clip.slab->axis, s.clip.slab->lo, s.clip.slab->hi};
    if (s.clip.plane) clip["plane"] = json::array{s.clip.plane->normal.x, s.clip.plane->normal.y, s.clip.plane->normal.z, s.clip.plane->offset};
    clip["cap"] = s.clip.cap;
    json::object o{{"culling", static_cast<int>(s.culling)},
                   {"cellTest", static_cast<int>(s.cellTest)},
                   {"caching", s.caching},
                   {"splat", s.splatThresholdPx},
                   {"byScalar", s.colourByScalar},
                   {"map", static_cast<int>(s.colourMap)},
                   {"background", vec(glm::dvec3(s.background))},
                   {"near", s.nearPlane},
                   {"splats", static_cast<int>(s.splats)},
                   {"holeFill", static_cast<int>(s.holeFill)},
                   {"secondRound", s.secondRound},
                   {"exactTest", s.exactTest},
                   {"carryOwners", s.carryOwners},
                   {"hidden", std::move(hidden)},
                   {"clip", std::move(clip)},
                   {"look", json::parse(protocol::typeLookToJson(s.look))},
                   {"ao", s.ambientOcclusion},
                   {"aoRadius", s.aoRadius},
                   {"outline", s.cellOutline}};
    if (s.colourRange) o["range"] = json::array{s.colourRange->x, s.colourRange->y};
    return o;
}

float f32(const json::value& v) { return static_cast<float>(v.to_number<double>()); }

gl::FrameSettings readSettings(const json::object& o) {
    gl::FrameSettings s;
    s.culling = static_cast<protocol::CullingMode>(o.at("culling").to_number<int>());
    s.cellTest = static_cast<protocol::CellTestMethod>(o.at("cellTest").to_number<int>());
    s.caching = o.at("caching").as_bool();
    s.splatThresholdPx = f32(o.at("splat"));
    s.colourByScalar = o.at("byScalar").as_bool();
    s.colourMap = static_cast<view::ColourMap>(o.at("map").to_number<int>());
    s.background = glm::vec3(readVec(o.at("background")));
    s.nearPlane = o.at("near").to_number<double>();
    s.splats = static_cast<gl::SplatMode>(o.at("splats").to_number<int>());
    s.holeFill = static_cast<gl::HoleFillMode>(o.at("holeFill").to_number<int>());
    s.secondRound = o.at("secondRound").as_bool();
    s.exactTest = o.at("exactTest").as_bool();
    s.carryOwners = o.at("carryOwners").as_bool();
    const json::array& hidden = o.at("hidden").as_array();
    for (std::size_t i = 0; i < s.hiddenTypes.size() && i < hidden.size(); ++i) s.hiddenTypes[i] = hidden[i].to_number<std::uint32_t>();
    const json::object& clip = o.at("clip").as_object();
    if (const json::value* slab = clip.if_contains("slab")) {
        const json::array& a = slab->as_array();
        s.clip.slab = protocol::ClipSlab{a.at(0).to_number<int>(), a.at(1).to_number<double>(), a.at(2).to_number<double>()};
    }
    if (const json::value* plane = clip.if_contains("plane")) {
        const json::array& a = plane->as_array();
        s.clip.plane = protocol::ClipPlane{{a.at(0).to_number<double>(), a.at(1).to_number<double>(), a.at(2).to_number<double>()}, a.at(3).to_number<double>()};
    }
    s.clip.cap = clip.at("cap").as_bool();
    auto look = protocol::readTypeLook(o.at("look"));
    if (auto* e = std::get_if<std::string>(&look)) throw std::runtime_error("a frame order's look: " + *e);
    s.look = std::get<protocol::TypeLook>(look);
    s.ambientOcclusion = o.at("ao").as_bool();
    s.aoRadius = f32(o.at("aoRadius"));
    s.cellOutline = o.at("outline").as_bool();
    if (const json::value* range = o.if_contains("range")) s.colourRange = glm::vec2(f32(range->as_array().at(0)), f32(range->as_array().at(1)));
    return s;
}

json::object keyJson(const service::FrameKey& k) { return {{"dataset", k.dataset}, {"timestep", k.timestep}, {"colourBy", k.colourBy}}; }
service::FrameKey readKey(const json::object& o) {
    return {o.at("dataset").to_number<std::size_t>(), o.at("timestep").to_number<std::uint64_t>(), std::string(o.at("colourBy").as_string())};
}

json::object orderJson(const service::FrameOrder& order) {
    return {{"key", keyJson(order.key)},
            {"still", order.view.still},
            {"view", order.view.id},
            {"eye", vec(order.camera.eye)},
            {"target", vec(order.camera.target)},
            {"up", vec(order.camera.up)},
            {"fov", order.camera.fovYDegrees},
            {"width", order.width},
            {"height", order.height},
            {"settings", settingsJson(order.settings)},
            {"highlight", json::value_from(order.highlightKeys)}};
}

service::FrameOrder readOrder(const json::object& o) {
    service::FrameOrder order;
    order.key = readKey(o.at("key").as_object());
    order.view = {o.at("still").as_bool(), o.at("view").to_number<std::uint64_t>()};
    order.camera.eye = readVec(o.at("eye"));
    order.camera.target = readVec(o.at("target"));
    order.camera.up = readVec(o.at("up"));
    order.camera.fovYDegrees = o.at("fov").to_number<double>();
    order.width = o.at("width").to_number<int>();
    order.height = o.at("height").to_number<int>();
    order.settings = readSettings(o.at("settings").as_object());
    order.highlightKeys = json::value_to<std::vector<std::uint32_t>>(o.at("highlight"));
    return order;
}

// What each rank measured of a frame, gathered on rank 0: render (its wall time), read, composite,
// glyphs drawn, particles held.
constexpr int kFigures = 5;
std::vector<double> gatherFigures(const dist::RankRenderer::Frame& f, std::uint64_t particles, const dist::Ranks& ranks) {
    const double mine[kFigures] = {f.local.wallMs, f.readMs, f.composite.compositeMs, static_cast<double>(f.local.glyphsDrawn()), static_cast<double>(particles)};
    std::vector<double> all(ranks.rank() == 0 ? static_cast<std::size_t>(kFigures * ranks.size()) : 0);
    MPI_Gather(mine, kFigures, MPI_DOUBLE, all.data(), kFigures, MPI_DOUBLE, 0, ranks.comm());
    return all;
}

// A particle of a rank's part as a pick reports it (the JSON a describe answers with).
json::object describeParticle(const gl::Scene& scene, std::uint32_t index, const std::vector<std::shared_ptr<gl::ScalarColumn>>& columns) {
    const data::ParticleSet& set = scene.particles();
    if (index >= set.size()) return {{"hit", false}};
    const auto& keys = scene.keys();
    const glm::dvec3 p = set.origin + glm::dvec3(set.positionOf(index));
    json::array values;
    for (const std::shared_ptr<gl::ScalarColumn>& c : columns) {
        const double v = c->valueAt(index);
        values.push_back(json::array{c->name(), std::isfinite(v) ? json::value(v) : json::value(nullptr)});
    }
    return {{"hit", true},
            {"id", keys ? keys->keyOf[index] : index},
            {"fileId", keys && keys->ids},
            {"type", set.types[set.typeOf(index)].name},
            {"position", vec(p)},
            {"radius", set.radiusOf(index)},
            {"values", std::move(values)}};
}

} // namespace

void configureForRanks(service::ServiceConfig& config, const dist::Ranks& ranks, ShareLoads* loads) {
    const int rank = ranks.rank(), size = ranks.size();
    if (loads)
        config.wrapSource = [loads](std::unique_ptr<data::ParticleSource> inner) { return loads->wrap(std::move(inner)); };
    else
        config.wrapSource = [rank, size](std::unique_ptr<data::ParticleSource> inner) -> std::unique_ptr<data::ParticleSource> {
            return std::make_unique<dist::RegionSource>(std::move(inner), rank, size);
        };
    if (config.eglDevice < 0) config.eglHardwareIndex = ranks.localRank();
}

RankLink::RankLink(dist::Ranks& ranks, bool sharedOccluders) : ranks_(ranks), sharedOccluders_(sharedOccluders) {}

RankLink::~RankLink() = default;

gl::FrameStats RankLink::draw(gl::FrameRenderer& renderer, gl::Scene& scene, const service::FrameOrder& order, gl::ViewHistory& history) {
    // What FrameRenderer would refuse is refused here, before any rank is told: a frame the
    // ranks began together they must end together.
    if (auto invalid = protocol::validateCamera(order.camera)) throw std::invalid_argument(*invalid);
    if (order.width < 1 || order.height < 1) throw std::invalid_argument("frame size must be at least 1 x 1");
    std::string text = json::serialize(json::object{{"op", "frame"}, {"order", orderJson(order)}});
    broadcastText(text, ranks_.comm());
    dist::RankRenderer::Frame f;
    try {
        if (!ranker_) ranker_ = std::make_unique<dist::RankRenderer>(ranks_.comm(), sharedOccluders_);
        f = ranker_->render(renderer, scene, order.camera, order.width, order.height, order.settings, &history, order.highlightKeys);
    } catch (const std::exception& e) {
        // The other ranks wait in this frame's collectives: no rank can go on without this one.
        std::fprintf(stderr, "glyphcast-server: rank 0 failed in a frame every rank draws (%s); ending every rank\n", e.what());
        MPI_Abort(ranks_.comm(), 1);
    }
    const std::vector<double> all = gatherFigures(f, scene.particles().size(), ranks_);
    FrameTimes t;
    std::vector<std::uint64_t> particles;
    for (int r = 0; r < ranks_.size(); ++r) {
        const double* v = all.data() + kFigures * r;
        t.render.push_back(v[0]);
        t.read.push_back(v[1]);
        t.composite.push_back(v[2]);
        t.glyphs.push_back(v[3]);
        particles.push_back(static_cast<std::uint64_t>(v[4]));
    }
    t.shade = f.shadeMs;
    t.compositeTotal = f.composite.compositeMs;
    t.bytes = f.composite.bytesSent;
    gl::FrameStats stats = f.local;
    stats.particles = 0;
    for (std::uint64_t p : particles) stats.particles += p;
    // Every rank's glyphs, counted as drawn (ownersDrawn + rayCast + splatted is what is read).
    stats.ownersDrawn = stats.splatted = 0;
    stats.rayCast = static_cast<std::uint64_t>(std::accumulate(t.glyphs.begin(), t.glyphs.end(), 0.0));
    {
        std::lock_guard lock(mutex_);
        frames_.push_back(std::move(t));
        if (frames_.size() > kTimesKept) frames_.pop_front();
        particles_ = std::move(particles);
    }
    return stats;
}

std::uint64_t RankLink::globalIdAt(int x, int y) const { return ranker_ ? ranker_->globalIdAt(x, y) : 0; }

std::optional<protocol::PickResult> RankLink::describe(int rank, const service::FrameKey& key, std::uint32_t index) {
    if (rank <= 0 || rank >= ranks_.size()) return std::nullopt;
    std::string text = json::serialize(json::object{{"op", "describe"}, {"rank", rank}, {"key", keyJson(key)}, {"index", index}});
    broadcastText(text, ranks_.comm());
    MPI_Status status;
    MPI_Probe(rank, kDescribeTag, ranks_.comm(), &status);
    int n = 0;
    MPI_Get_count(&status, MPI_CHAR, &n);
    std::string reply(static_cast<std::size_t>(n), '\0');
    MPI_Recv(reply.data(), n, MPI_CHAR, rank, kDescribeTag, ranks_.comm(), MPI_STATUS_IGNORE);
    const json::object o = json::parse(reply).as_object();
    if (!o.at("hit").as_bool()) return std::nullopt;
    protocol::PickResult p;
    p.hit = true;
    p.id = o.at("id").to_number<std::uint32_t>();
    p.idIsFileId = o.at("fileId").as_bool();
    p.typeName = std::string(o.at("type").as_string());
    const glm::dvec3 pos = readVec(o.at("position"));
    p.position = {pos.x, pos.y, pos.z};
    p.radius = o.at("radius").to_number<double>();
    for (const json::value& v : o.at("values").as_array()) {
        const json::array& pair = v.as_array();
        p.values.emplace_back(std::string(pair.at(0).as_string()), pair.at(1).is_null() ? std::nan("") : pair.at(1).to_number<double>());
    }
    return p;
}

void RankLink::forget(const service::ViewOf& view) {
    std::string text = json::serialize(json::object{{"op", "forget"}, {"still", view.still}, {"view", view.id}});
    broadcastText(text, ranks_.comm());
}

void RankLink::fillStats(service::StatsSnapshot& s) const {
    std::lock_guard lock(mutex_);
    if (frames_.empty()) return;
    auto quantile = [](std::vector<double> v, double q) {
        std::sort(v.begin(), v.end());
        return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
    };
    std::vector<double> composite, shade, bytes;
    for (const FrameTimes& t : frames_) {
        composite.push_back(t.compositeTotal);
        shade.push_back(t.shade);
        bytes.push_back(static_cast<double>(t.bytes));
    }
    s.compositeP50 = quantile(composite, 0.5);
    s.compositeP95 = quantile(composite, 0.95);
    s.shadeP50 = quantile(shade, 0.5);
    s.compositeBytesP50 = static_cast<std::uint64_t>(quantile(bytes, 0.5));
    const std::size_t n = frames_.back().render.size();
    for (std::size_t r = 0; r < n; ++r) {
        std::vector<double> render, read, comp, glyphs;
        for (const FrameTimes& t : frames_) {
            if (t.render.size() != n) continue;
            render.push_back(t.render[r]);
            read.push_back(t.read[r]);
            comp.push_back(t.composite[r]);
            glyphs.push_back(t.glyphs[r]);
        }
        service::StatsSnapshot::Rank rank;
        rank.rank = static_cast<int>(r);
        rank.particles = r < particles_.size() ? particles_[r] : 0;
        rank.renderP50 = quantile(render, 0.5);
        rank.renderP95 = quantile(render, 0.95);
        rank.readP50 = quantile(read, 0.5);
        rank.compositeP50 = quantile(comp, 0.5);
        rank.glyphsP50 = quantile(glyphs, 0.5);
        s.ranks.push_back(rank);
    }
}

void RankLink::stop() {
    if (stopped_) return;
    stopped_ = true;
    std::string text = R"({"op":"stop"})";
    broadcastText(text, ranks_.comm());
}

int runRankWorker(service::ServiceConfig config, dist::Ranks& ranks, bool sharedOccluders) {
    const std::string me = "rank " + std::to_string(ranks.rank()) + ": ";
    auto log = [&](const std::string& line) {
        if (config.log) config.log(me + line);
    };
    // A Ctrl-C or SIGTERM reaches every rank (mpirun passes it on): rank 0 shuts down and then
    // stops this loop, which must not die under it mid-collective.
    std::signal(SIGINT, SIG_IGN);
    std::signal(SIGTERM, SIG_IGN);
    try {
        gl::EglContext context(service::eglOptionsOf(config));
        service::TimestepCacheConfig cache = service::cacheConfigOf(config);
        cache.log = log;
        service::TimestepCache scenes(config.datasets, std::move(cache));
        log("ready, " + context.renderer());
        service::RendererPool pool;
        pool.setEngine(gl::FrameRenderer::resolve(config.renderer), config.cpuThreads);
        std::unique_ptr<dist::RankRenderer> ranker;
        for (;;) {
            std::string text;
            broadcastText(text, ranks.comm());
            const json::object command = json::parse(text).as_object();
            const std::string_view op = command.at("op").as_string();
            if (op == "stop") break;
            if (op == "forget") {
                const std::uint64_t id = command.at("view").to_number<std::uint64_t>();
                if (command.at("still").as_bool()) pool.forgetStills(id);
                else pool.forgetSession(id);
                continue;
            }
            if (op == "describe") {
                if (command.at("rank").to_number<int>() != ranks.rank()) continue;
                const service::FrameKey key = readKey(command.at("key").as_object());
                const service::TimestepCache::Lookup found = scenes.acquire({key.dataset, key.timestep, ""});
                const std::uint32_t index = command.at("index").to_number<std::uint32_t>();
                const json::object reply = found.scene ? describeParticle(*found.scene, index, scenes.columnsOf(key.dataset, key.timestep, *found.scene))
                                                       : json::object{{"hit", false}};
                const std::string out = json::serialize(reply);
                MPI_Send(out.data(), static_cast<int>(out.size()), MPI_CHAR, 0, kDescribeTag, ranks.comm());
                continue;
            }
            service::FrameOrder order = readOrder(command.at("order").as_object());
            if (!ranker) ranker = std::make_unique<dist::RankRenderer>(ranks.comm(), sharedOccluders);
            // Rank 0 drew from its own part of this timestep: this rank's loads too, if it lags.
            service::TimestepCache::Lookup found = scenes.acquire(order.key);
            while (found.state == service::TimestepCache::State::Loading) {
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
                found = scenes.acquire(order.key);
            }
            dist::RankRenderer::Frame f;
            std::uint64_t particles = 0;
            if (found.scene) {
                order.settings.column = found.column.get();
                gl::ViewHistory& history = order.view.still ? pool.stillHistory(order.view.id) : pool.sessionHistory(order.view.id);
                f = ranker->render(pool.rendererFor(order.width, order.height), *found.scene, order.camera, order.width, order.height, order.settings, &history,
                                   order.highlightKeys);
                particles = found.scene->particles().size();
            } else {
                log("timestep " + std::to_string(order.key.timestep) + " failed: " + found.error + "; drawing nothing of it");
                f = ranker->renderNothing(order.width, order.height, order.settings.ambientOcclusion, order.highlightKeys);
            }
            gatherFigures(f, particles, ranks);
        }
        pool.clear();
        scenes.clear();
    } catch (const std::exception& e) {
        log(std::string("failed: ") + e.what());
        MPI_Abort(ranks.comm(), 1);
    }
    return 0;
}

} // namespace glyphcast::ranks
