#include "server/net/ApiRoutes.h"

#include "server/net/HttpText.h"
#include "server/service/ApiRequests.h"

#include <boost/json.hpp>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace glyphcast::net {

namespace json = boost::json;

namespace {

// /api/jobs: the list, or a new job.
Reply jobsRoot(service::JobManager& jobs, const service::RenderService& service, Method method, const std::string& body) {
    if (method == Method::Get || method == Method::Head) return Reply::json(toJson(jobs.list()));
    if (method != Method::Post) return Reply::error(protocol::ErrorCode::MethodNotAllowed, "GET or POST here");
    if (auto refused = jobRefusedEarly(jobs)) return *refused;
    return submitJob(jobs, service, body);
}

} // namespace

std::optional<Reply> jobRefusedEarly(const service::JobManager& jobs) {
    const auto e = jobs.refusesAll();
    if (!e) return std::nullopt;
    Reply res = Reply::error(*e);
    res.headers.push_back({"Retry-After", "10"});
    return res;
}

Reply submitJob(service::JobManager& jobs, const service::RenderService& service, const std::string& body) {
    auto parsed = service::parseJobRequest(body, service.datasets(), service.config().limits, jobs.config().maxFrames);
    if (auto* e = std::get_if<protocol::Error>(&parsed)) return Reply::error(*e);
    auto submitted = jobs.submit(std::move(std::get<service::JobRequest>(parsed)));
    if (auto* e = std::get_if<protocol::Error>(&submitted)) {
        Reply res = Reply::error(*e);
        if (res.status == 503) res.headers.push_back({"Retry-After", "10"});
        return res;
    }
    const std::string& id = std::get<std::string>(submitted);
    Reply res = Reply::json(toJson(*jobs.status(id)));
    res.status = 202;
    res.headers.push_back({"Location", "/api/jobs/" + id});
    return res;
}

namespace {

// /api/jobs/ID/frames/K: the frame's file.
Reply jobFrame(service::JobManager& jobs, const std::string& id, const std::string& k) {
    if (k.empty() || k.size() > 9 || k.find_first_not_of("0123456789") != std::string::npos)
        return Reply::error(protocol::ErrorCode::BadRequest, "frame numbers count from 0");
    const std::size_t index = std::stoul(k);
    const auto st = jobs.status(id);
    if (!st) return Reply::error(protocol::ErrorCode::NotFound, "no job " + id);
    if (index >= st->frames) return Reply::error(protocol::ErrorCode::NotFound, "job " + id + " has " + std::to_string(st->frames) + " frames, numbered from 0");
    const auto file = jobs.frame(id, index);
    if (!file)
        return Reply::error(protocol::ErrorCode::NotFound, "frame " + k + " of job " + id + " is not rendered (" + std::to_string(st->framesDone) + " of " +
                                                  std::to_string(st->frames) + " are)");
    std::ifstream in(*file, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    if (!in) return Reply::error(protocol::ErrorCode::NotFound, "frame " + k + " is gone (the job was deleted)");
    Reply res;
    res.contentType = protocol::imageContentType(st->format);
    res.cacheControl = "no-store";
    res.body = bytes.str();
    res.fileBody = true;
    return res;
}

// /api/jobs/ID/movie.mp4: the job's MP4 once it is written whole.
Reply jobMovie(service::JobManager& jobs, const std::string& id) {
    const auto st = jobs.status(id);
    if (!st) return Reply::error(protocol::ErrorCode::NotFound, "no job " + id);
    if (!st->movie) return Reply::error(protocol::ErrorCode::NotFound, "job " + id + " makes no movie (ask for \"movie\": \"mp4\")");
    const auto file = jobs.movie(id);
    if (!file) return Reply::error(protocol::ErrorCode::NotFinished, "job " + id + " is " + std::string(service::jobStateName(st->state)) + "; its movie is ready when it is done");
    std::ifstream in(*file, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    if (!in) return Reply::error(protocol::ErrorCode::NotFound, "the movie is gone (the job was deleted)");
    Reply res;
    res.contentType = "video/mp4";
    res.cacheControl = "no-store";
    res.body = bytes.str();
    res.fileBody = true;
    return res;
}

} // namespace

Reply bookmarksReply(service::BookmarkStore& store, const service::RenderService& service, Method method, std::string_view target, const std::string& body) {
    std::optional<std::string> dataset = queryParam(target, "dataset"), name = queryParam(target, "name");
    std::string view;
    if (method == Method::Post) {
        boost::system::error_code ec;
        const json::value v = json::parse(body, ec);
        const json::object* o = v.if_object();
        if (ec || !o) return Reply::error(protocol::ErrorCode::BadRequest, "POST {\"dataset\", \"name\", \"view\"}");
        for (const auto& [key, value] : *o) {
            if ((key == "dataset" || key == "name") && value.is_string()) (key == "dataset" ? dataset : name) = std::string(value.as_string());
            else if (key == "view" && (value.is_object() || value.is_string())) view = json::serialize(value);
            else return Reply::error(protocol::ErrorCode::BadRequest, "a bookmark is {\"dataset\": string, \"name\": string, \"view\": object or string}; not \"" + std::string(key) + "\"");
        }
        if (view.empty()) return Reply::error(protocol::ErrorCode::BadRequest, "a bookmark needs a \"view\" (an object or string)");
    }
    if (!dataset) return Reply::error(protocol::ErrorCode::BadRequest, "name the data set: ?dataset=NAME");
    const auto datasets = service.datasets();
    if (std::none_of(datasets.begin(), datasets.end(), [&](const protocol::DatasetInfo& d) { return d.name == *dataset; }))
        return Reply::error(protocol::ErrorCode::UnknownDataset, "no data set named \"" + *dataset + "\"");
    if (method == Method::Post) {
        if (!name) return Reply::error(protocol::ErrorCode::BadRequest, "a bookmark needs a \"name\"");
        if (auto e = store.put(*dataset, *name, view)) return Reply::error(e->code, e->message);
    } else if (method == Method::Delete) {
        if (!name) return Reply::error(protocol::ErrorCode::BadRequest, "name the bookmark: ?dataset=NAME&name=NAME");
        if (!store.remove(*dataset, *name)) return Reply::error(protocol::ErrorCode::NotFound, "no bookmark \"" + *name + "\" of \"" + *dataset + "\"");
    } else if (method != Method::Get && method != Method::Head) {
        return Reply::error(protocol::ErrorCode::MethodNotAllowed, "GET, POST or DELETE here");
    }
    json::array marks;
    for (const service::Bookmark& b : store.list(*dataset)) marks.push_back(json::object{{"name", b.name}, {"view", json::parse(b.view)}, {"saved_unix_ms", b.savedUnixMs}});
    Reply res = Reply::json(json::serialize(json::object{{"dataset", *dataset}, {"bookmarks", std::move(marks)}}));
    if (method == Method::Post) res.status = 201;
    return res;
}

Reply datasetsReply(const service::RenderService& service) { return Reply::json(protocol::toJson(service.datasets())); }

Reply statsReply(const service::RenderService& service, std::chrono::steady_clock::time_point started) {
    const service::RenderService::Stats s = service.stats();
    json::object out{
        {"sessions", s.sessions},
        {"fps", s.fps},
        {"frames", s.frames},
        {"stills", s.stills},
        {"dropped", s.dropped},
        {"render_ms", json::object{{"p50", s.renderP50}, {"p95", s.renderP95}, {"p99", s.renderP99}}},
        {"encode_ms", json::object{{"p50", s.encodeP50}, {"p95", s.encodeP95}, {"p99", s.encodeP99}}},
        {"bytes_sent", s.bytesSent},
        {"memory", json::object{{"host_bytes", s.hostBytes}, {"gpu_bytes", s.gpuBytes}, {"video_encoder_bytes", s.videoEncoderBytes}}},
        {"video", json::object{{"encoders", s.videoEncoders}, {"key_frames", s.keyFrames}}},
        {"cache", json::object{{"budget_bytes", s.cacheBudgetBytes}, {"bytes", s.cacheBytes}, {"timesteps", s.cacheEntries}, {"loading", s.cacheLoading},
                               {"loads", s.cacheLoads}, {"failed_loads", s.cacheFailedLoads}, {"evictions", s.cacheEvictions}, {"hits", s.cacheHits},
                               {"misses", s.cacheMisses}, {"load_ms_mean", s.cacheLoadMsMean}, {"kept_layouts", s.cacheKeptLayouts}}},
        {"renderer", service.rendererName()},
        {"engine", service.engineName()},
        {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count()}};
    if (!s.ranks.empty()) {
        // On MPI ranks: each rank's part of the frames and the composite (docs/DISTRIBUTED.md).
        json::array ranks;
        for (const auto& r : s.ranks)
            ranks.push_back(json::object{{"rank", r.rank}, {"particles", r.particles}, {"render_ms", json::object{{"p50", r.renderP50}, {"p95", r.renderP95}}},
                                         {"read_ms_p50", r.readP50}, {"composite_ms_p50", r.compositeP50}, {"glyphs_drawn_p50", r.glyphsP50}});
        out["ranks"] = std::move(ranks);
        out["composite"] = json::object{{"ms", json::object{{"p50", s.compositeP50}, {"p95", s.compositeP95}}}, {"shade_ms_p50", s.shadeP50},
                                        {"bytes_sent_p50", s.compositeBytesP50}};
    }
    return Reply::json(json::serialize(out));
}

Reply jobsReply(service::JobManager* jobs, const service::RenderService& service, Method method, std::string_view path, const std::string& body) {
    if (!jobs) return Reply::error(protocol::ErrorCode::NotFound, "this server runs no jobs (see --jobs-dir)");
    if (path == "/api/jobs" || path == "/api/jobs/") return jobsRoot(*jobs, service, method, body);
    // /api/jobs/ID[/frames/K]
    std::string_view rest = path.substr(std::string_view("/api/jobs/").size());
    const std::string id(rest.substr(0, rest.find('/')));
    rest = rest.substr(id.size());
    const bool get = method == Method::Get || method == Method::Head;
    if (rest.empty()) {
        if (method == Method::Delete) {
            switch (jobs->remove(id)) {
            case service::JobManager::Removal::Unknown: return Reply::error(protocol::ErrorCode::NotFound, "no job " + id);
            case service::JobManager::Removal::Cancelled: return Reply::json(toJson(*jobs->status(id)));
            case service::JobManager::Removal::Deleted: return Reply::json(R"({"deleted":true})");
            }
        }
        if (!get) return Reply::error(protocol::ErrorCode::MethodNotAllowed, "GET or DELETE here");
        const auto st = jobs->status(id);
        if (!st) return Reply::error(protocol::ErrorCode::NotFound, "no job " + id);
        return Reply::json(toJson(*st));
    }
    if (rest == "/movie.mp4" && get) return jobMovie(*jobs, id);
    constexpr std::string_view framesPrefix = "/frames/";
    if (!rest.starts_with(framesPrefix) || !get) return Reply::error(protocol::ErrorCode::NotFound, "no such API");
    return jobFrame(*jobs, id, std::string(rest.substr(framesPrefix.size())));
}

} // namespace glyphcast::net