#include "server/service/ApiRequests.h"

#include "protocol/CameraJson.h"
#include "protocol/CameraPath.h"
#include "protocol/Clip.h"

#include <boost/json.hpp>

#include <algorithm>
#include <cmath>

namespace glyphcast::service {
namespace {

namespace json = boost::json;

protocol::Error bad(std::string message) { return protocol::Error{protocol::ErrorCode::BadRequest, std::move(message)}; }

bool readInt(const json::value& v, std::int64_t lo, std::int64_t hi, std::int64_t& out) {
    if (v.is_int64()) out = v.get_int64();
    else if (v.is_uint64() && v.get_uint64() <= static_cast<std::uint64_t>(hi)) out = static_cast<std::int64_t>(v.get_uint64());
    else if (v.is_double() && std::floor(v.get_double()) == v.get_double() && std::abs(v.get_double()) < 9e15) out = static_cast<std::int64_t>(v.get_double());
    else return false;
    return out >= lo && out <= hi;
}

// The fields a still and a job share; `extra` handles the rest (returns false for unknown).
template <class Extra>
std::optional<protocol::Error> parseCommon(const json::object& o, const std::vector<protocol::DatasetInfo>& datasets, const protocol::Limits& limits,
                                      StillRequest& r, Extra&& extra) {
    for (const auto& [key, value] : o) {
        if (key == "dataset") {
            const json::string* s = value.if_string();
            if (!s) return bad("\"dataset\" must be a string");
            std::size_t i = 0;
            while (i < datasets.size() && datasets[i].name != std::string_view(*s)) ++i;
            if (i == datasets.size()) return protocol::Error{protocol::ErrorCode::UnknownDataset, "no data set named \"" + std::string(*s) + "\""};
            r.dataset = i;
        } else if (key == "width" || key == "height") {
            const int max = key == "width" ? limits.maxWidth : limits.maxHeight;
            std::int64_t n = 0;
            if (!readInt(value, 1, max, n)) return bad("\"" + std::string(key) + "\" must be an integer in 1.." + std::to_string(max));
            (key == "width" ? r.width : r.height) = static_cast<int>(n);
        } else if (key == "format") {
            const json::string* s = value.if_string();
            const auto format = s ? protocol::parseImageFormat(*s) : std::nullopt;
            if (!format) return bad("\"format\" must be png, jpg or exr");
            r.format = *format;
        } else if (key == "quality") {
            std::int64_t n = 0;
            if (!readInt(value, 1, 100, n)) return bad("\"quality\" must be an integer in 1..100");
            r.quality = static_cast<int>(n);
        } else if (key == "culling") {
            const json::string* s = value.if_string();
            const auto mode = s ? protocol::parseCullingMode(*s) : std::nullopt;
            if (!mode) return bad("\"culling\" must be none, cell, vertex or both");
            r.culling = *mode;
        } else if (key == "cellTest") {
            const json::string* s = value.if_string();
            const auto method = s ? protocol::parseCellTestMethod(*s) : std::nullopt;
            if (!method) return bad("\"cellTest\" must be hzb or queries");
            r.cellTest = *method;
        } else if (key == "colourBy" || key == "colorBy") {
            const json::string* s = value.if_string();
            if (!s || s->size() > 64) return bad("\"colourBy\" must be a string of at most 64 characters");
            r.colourBy = std::string(*s);
        } else if (key == "hiddenTypes") {
            const json::array* a = value.if_array();
            if (!a || a->size() > protocol::kMaxTypes) return bad("\"hiddenTypes\" must be an array of at most 256 type names");
            for (const json::value& name : *a) {
                const json::string* s = name.if_string();
                if (!s || s->size() > 64) return bad("\"hiddenTypes\" must hold type names of at most 64 characters");
                r.hiddenTypes.emplace_back(*s);
            }
        } else if (key == "colourMap" || key == "colorMap") {
            const json::string* s = value.if_string();
            const auto map = s ? protocol::parseColourMap(*s) : std::nullopt;
            if (!map) return bad("\"colourMap\" must be viridis, coolwarm or categorical");
            r.colourMap = *map;
        } else if (key == "colourRange" || key == "colorRange") {
            protocol::ColourRange range;
            if (!value.is_null()) {
                const json::array* a = value.if_array();
                const bool numbers = a && a->size() == 2 && (*a)[0].is_number() && (*a)[1].is_number();
                if (numbers) {
                    range.automatic = false;
                    range.lo = (*a)[0].to_number<double>();
                    range.hi = (*a)[1].to_number<double>();
                }
                if (!numbers || !std::isfinite(range.lo) || !std::isfinite(range.hi) || std::abs(range.lo) > 3.4e38 || std::abs(range.hi) > 3.4e38 ||
                    range.lo > range.hi)
                    return bad("\"colourRange\" must be null (the timestep's own) or [lo, hi] of finite numbers, lo <= hi");
            }
            r.colourRange = range;
        } else if (key == "ambientOcclusion" || key == "outline") {
            if (!value.is_bool()) return bad("\"" + std::string(key) + "\" must be true or false");
            (key == "outline" ? r.outline : r.ambientOcclusion) = value.get_bool();
        } else if (key == "look") {
            protocol::TypeLookParseResult look = protocol::readTypeLook(value);
            if (auto* e = std::get_if<std::string>(&look)) return bad(*e);
            r.look = std::get<protocol::TypeLook>(look);
        } else if (key == "clip") {
            protocol::ClipParseResult clip = protocol::readClip(value);
            if (auto* e = std::get_if<std::string>(&clip)) return bad(*e);
            r.clip = std::get<protocol::Clip>(clip);
        } else if (!extra(key, value)) {
            return bad("unknown field \"" + std::string(key) + "\"");
        }
    }
    if (auto e = protocol::colourByError(datasets[r.dataset], r.colourBy)) return bad(*e);
    return std::nullopt;
}

std::variant<json::object, protocol::Error> parseBody(std::string_view body) {
    boost::system::error_code ec;
    json::parse_options options;
    options.max_depth = 16;
    json::value v = json::parse(json::string_view(body.data(), body.size()), ec, {}, options);
    if (ec) return bad("the body is not valid JSON: " + ec.message());
    if (!v.is_object()) return bad("the body must be a JSON object");
    return std::move(v.as_object());
}

} // namespace

std::variant<StillRequest, protocol::Error> parseRenderRequest(std::string_view body, const std::vector<protocol::DatasetInfo>& datasets,
                                                          const protocol::Limits& limits) {
    auto parsed = parseBody(body);
    if (auto* refusal = std::get_if<protocol::Error>(&parsed)) return *refusal;
    const json::object& o = std::get<json::object>(parsed);
    StillRequest r;
    std::optional<protocol::Camera> camera;
    std::optional<protocol::ViewName> view;
    std::optional<protocol::Error> fieldError;
    std::optional<std::uint64_t> timestep;
    auto extra = [&](std::string_view key, const json::value& value) {
        if (key == "camera") {
            const json::object* fields = value.if_object();
            auto c = fields ? protocol::readCamera(*fields) : protocol::CameraParseResult{protocol::CameraParseError{"camera must be a JSON object"}};
            if (auto* e = std::get_if<protocol::CameraParseError>(&c)) fieldError = bad("\"camera\": " + e->message);
            else camera = std::get<protocol::Camera>(c);
        } else if (key == "view") {
            const json::string* s = value.if_string();
            view = s ? protocol::parseViewName(std::string_view(*s)) : std::nullopt;
            if (!view) fieldError = bad("\"view\" must be front, back, top, side or iso");
        } else if (key == "timestep") {
            std::int64_t n = 0;
            if (!readInt(value, 0, INT64_MAX, n)) fieldError = bad("\"timestep\" must be a non-negative integer");
            else timestep = static_cast<std::uint64_t>(n);
        } else return false;
        return true;
    };
    if (auto e = parseCommon(o, datasets, limits, r, extra)) return *e;
    if (fieldError) return *fieldError;
    if (camera && view) return bad("give \"camera\" or \"view\", not both");
    const protocol::DatasetInfo& info = datasets[r.dataset];
    if (timestep) {
        if (*timestep >= info.timesteps)
            return bad("timestep " + std::to_string(*timestep) + " of \"" + info.name + "\", which has " + std::to_string(info.timesteps));
        r.timestep = *timestep;
    }
    r.camera = camera ? *camera : protocol::namedView(view.value_or(protocol::ViewName::Front), info.bounds, static_cast<double>(r.width) / r.height);
    return r;
}

std::variant<JobRequest, protocol::Error> parseJobRequest(std::string_view body, const std::vector<protocol::DatasetInfo>& datasets,
                                                     const protocol::Limits& limits, std::size_t maxFrames) {
    auto parsed = parseBody(body);
    if (auto* refusal = std::get_if<protocol::Error>(&parsed)) return *refusal;
    const json::object& o = std::get<json::object>(parsed);
    JobRequest job;
    std::optional<protocol::CameraPath> path;
    std::optional<std::int64_t> frames;
    std::optional<double> fps;
    std::optional<protocol::Error> fieldError;
    auto extra = [&](std::string_view key, const json::value& value) {
        if (key == "path") {
            auto p = protocol::readCameraPath(value);
            if (auto* e = std::get_if<std::string>(&p)) fieldError = bad("\"path\": " + *e);
            else path = std::get<protocol::CameraPath>(p);
        } else if (key == "frames") {
            std::int64_t n = 0;
            if (!readInt(value, 1, static_cast<std::int64_t>(maxFrames), n)) fieldError = bad("\"frames\" must be an integer in 1.." + std::to_string(maxFrames));
            else frames = n;
        } else if (key == "movie") {
            const json::string* s = value.if_string();
            if (!value.is_null() && (!s || *s != "mp4")) fieldError = bad("\"movie\" must be \"mp4\" or null (the frames alone)");
            else job.movie = s != nullptr;
        } else if (key == "fps") {
            if (!value.is_number() || !(value.to_number<double>() > 0.0) || !(value.to_number<double>() <= 1000.0))
                fieldError = bad("\"fps\" must be a number in (0, 1000]");
            else fps = value.to_number<double>();
        } else return false;
        return true;
    };
    if (auto e = parseCommon(o, datasets, limits, job.still, extra)) return *e;
    if (fieldError) return *fieldError;
    if (!path) return bad("a job needs a \"path\"");
    if (frames && fps) return bad("give \"frames\" or \"fps\", not both");
    const std::size_t count = frames ? static_cast<std::size_t>(*frames) : protocol::pathFrameCount(*path, fps.value_or(24.0));
    // The movie plays the path in its own time: frames over the duration, else the rate given.
    job.fps = fps ? *fps : frames && path->duration() > 0 && *frames > 1 ? static_cast<double>(*frames - 1) / path->duration() : 24.0;
    job.fps = std::clamp(job.fps, 0.1, 1000.0);
    if (job.movie && job.still.format == protocol::ImageFormat::Exr) return bad("a movie is made of PNG or JPEG frames, not EXR");
    if (count > maxFrames) return bad("the path at that frame rate is " + std::to_string(count) + " frames; the limit is " + std::to_string(maxFrames));
    const protocol::DatasetInfo& info = datasets[job.still.dataset];
    auto samples = protocol::samplePath(*path, count, info.bounds, static_cast<double>(job.still.width) / job.still.height);
    if (auto* e = std::get_if<std::string>(&samples)) return bad("\"path\": " + *e);
    job.frames = std::move(std::get<std::vector<protocol::CameraSample>>(samples));
    return job;  // JobManager::submit checks the timesteps against the data set
}

} // namespace glyphcast::service