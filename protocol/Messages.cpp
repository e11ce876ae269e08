#include "protocol/Messages.h"

#include <algorithm>

#include "protocol/CameraJson.h"

#include <boost/json.hpp>

#include <cmath>
#include <cstdio>

namespace glyphcast::protocol {
namespace {

namespace json = boost::json;

Error bad(std::string message) { return Error{ErrorCode::BadMessage, std::move(message)}; }

// Field readers: each returns an error message, or nullopt when `out` was set.
std::optional<std::string> readUint(const json::value& v, const char* name, std::uint64_t max, std::uint64_t& out) {
    if (v.is_uint64()) out = v.get_uint64();
    else if (v.is_int64() && v.get_int64() >= 0) out = static_cast<std::uint64_t>(v.get_int64());
    else if (v.is_double() && v.get_double() >= 0 && v.get_double() <= 9007199254740992.0 && std::floor(v.get_double()) == v.get_double())
        out = static_cast<std::uint64_t>(v.get_double());
    else return std::string("\"") + name + "\" must be a non-negative integer";
    if (out > max) return std::string("\"") + name + "\" must be at most " + std::to_string(max);
    return std::nullopt;
}

std::optional<std::string> readNumber(const json::value& v, const char* name, double lo, double hi, double& out) {
    if (!v.is_number()) return std::string("\"") + name + "\" must be a number";
    out = v.to_number<double>();
    if (!std::isfinite(out) || out < lo || out > hi) {
        char buffer[160];
        std::snprintf(buffer, sizeof buffer, "\"%s\" must be a finite number in [%g, %g]", name, lo, hi);
        return std::string(buffer);
    }
    return std::nullopt;
}

std::optional<std::string> readString(const json::value& v, const char* name, std::size_t maxLength, std::string& out) {
    const json::string* s = v.if_string();
    if (!s) return std::string("\"") + name + "\" must be a string";
    if (s->size() > maxLength) return std::string("\"") + name + "\" is longer than " + std::to_string(maxLength) + " characters";
    out.assign(s->data(), s->size());
    return std::nullopt;
}

std::optional<std::string> readChoice(const json::value& v, const char* name, std::initializer_list<const char*> choices, std::string& out) {
    if (auto e = readString(v, name, 32, out)) return e;
    std::string list;
    for (const char* c : choices) {
        if (out == c) return std::nullopt;
        list += list.empty() ? "" : ", ";
        list += c;
    }
    return std::string("\"") + name + "\" must be one of " + list;
}

// What a client decodes, most wanted first: names the server does not know are kept (and
// passed over), so a newer page may offer more.
std::optional<std::string> readCodecs(const json::value& v, std::vector<std::string>& out) {
    const json::array* a = v.if_array();
    if (!a || a->size() > 8) return std::string("\"codecs\" must be an array of at most 8 strings");
    out.clear();
    for (const json::value& c : *a) {
        std::string codec;
        if (auto e = readString(c, "codecs", 16, codec)) return e;
        out.push_back(std::move(codec));
    }
    return std::nullopt;
}

std::string unknownField(std::string_view type, std::string_view key) {
    return "unknown field \"" + std::string(key) + "\" in a " + std::string(type) + " message";
}

ParseResult parseHello(const json::object& o) {
    Hello h;
    for (const auto& [key, value] : o) {
        if (key == "type") continue;
        if (key == "token") {
            if (auto e = readString(value, "token", 256, h.token)) return bad(*e);
        } else if (key == "client") {
            if (auto e = readString(value, "client", 256, h.client)) return bad(*e);
        } else if (key == "codecs") {
            if (auto e = readCodecs(value, h.codecs)) return bad(*e);
        } else return bad(unknownField("hello", key));
    }
    return ClientMessage{std::move(h)};
}

ParseResult parseCamera(const json::object& o) {
    CameraUpdate c;
    bool haveSeq = false;
    for (const auto& [key, value] : o) {
        if (key == "type") continue;
        if (key == "seq") {
            if (auto e = readUint(value, "seq", UINT64_MAX, c.seq)) return bad(*e);
            haveSeq = true;
        } else if (key != "eye" && key != "target" && key != "up" && key != "fov") {
            return bad(unknownField("camera", key));
        }
    }
    if (!haveSeq) return bad("a camera message needs \"seq\"");
    CameraParseResult parsed = readCamera(o, {"type", "seq"});
    if (auto* e = std::get_if<CameraParseError>(&parsed)) return bad(e->message);
    c.camera = std::get<Camera>(parsed);
    return ClientMessage{c};
}

ParseResult parseViewport(const json::object& o, const Limits& limits) {
    Viewport v;
    bool haveW = false, haveH = false;
    for (const auto& [key, value] : o) {
        if (key == "type") continue;
        std::uint64_t n = 0;
        if (key == "width") {
            if (auto e = readUint(value, "width", static_cast<std::uint64_t>(limits.maxWidth), n)) return bad(*e);
            v.width = static_cast<int>(n);
            haveW = true;
        } else if (key == "height") {
            if (auto e = readUint(value, "height", static_cast<std::uint64_t>(limits.maxHeight), n)) return bad(*e);
            v.height = static_cast<int>(n);
            haveH = true;
        } else if (key == "dpr") {
            if (auto e = readNumber(value, "dpr", 0.25, 8.0, v.devicePixelRatio)) return bad(*e);
        } else return bad(unknownField("viewport", key));
    }
    if (!haveW || !haveH) return bad("a viewport message needs \"width\" and \"height\"");
    if (v.width < 1 || v.height < 1) return bad("\"width\" and \"height\" must be at least 1");
    return ClientMessage{v};
}

ParseResult parseSettings(const json::object& o) {
    Settings s;
    for (const auto& [key, value] : o) {
        if (key == "type") continue;
        std::string text;
        std::uint64_t n = 0;
        double x = 0;
        if (key == "dataset") {
            if (auto e = readString(value, "dataset", 128, text)) return bad(*e);
            if (text.empty()) return bad("\"dataset\" must not be empty");
            s.dataset = text;
        } else if (key == "timestep") {
            if (auto e = readUint(value, "timestep", 1u << 30, n)) return bad(*e);
            s.timestep = n;
        } else if (key == "culling") {
            if (auto e = readChoice(value, "culling", {"none", "cell", "vertex", "both"}, text)) return bad(*e);
            s.culling = parseCullingMode(text);
        } else if (key == "cellTest") {
            if (auto e = readChoice(value, "cellTest", {"hzb", "queries"}, text)) return bad(*e);
            s.cellTest = parseCellTestMethod(text);
        } else if (key == "colourBy" || key == "colorBy") {
            if (auto e = readString(value, "colourBy", 64, text)) return bad(*e);
            s.colourBy = text;
        } else if (key == "colourMap" || key == "colorMap") {
            if (auto e = readChoice(value, "colourMap", {"viridis", "coolwarm", "categorical"}, text)) return bad(*e);
            s.colourMap = parseColourMap(text);
        } else if (key == "colourRange" || key == "colorRange") {
            ColourRange range;
            if (!value.is_null()) {
                const json::array* a = value.if_array();
                if (!a || a->size() != 2) return bad("\"colourRange\" must be null (the timestep's own) or [lo, hi]");
                range.automatic = false;
                if (auto e = readNumber((*a)[0], "colourRange", -3.4e38, 3.4e38, range.lo)) return bad(*e);
                if (auto e = readNumber((*a)[1], "colourRange", -3.4e38, 3.4e38, range.hi)) return bad(*e);
                if (range.lo > range.hi) return bad("\"colourRange\" needs lo <= hi");
            }
            s.colourRange = range;
        } else if (key == "interactiveQuality") {
            if (auto e = readUint(value, "interactiveQuality", 100, n)) return bad(*e);
            if (n < 1) return bad("\"interactiveQuality\" must be 1..100");
            s.interactiveQuality = static_cast<int>(n);
        } else if (key == "interactiveScale") {
            if (auto e = readNumber(value, "interactiveScale", 0.1, 1.0, x)) return bad(*e);
            s.interactiveScale = x;
        } else if (key == "stillFormat") {
            if (auto e = readChoice(value, "stillFormat", {"png", "jpeg"}, text)) return bad(*e);
            s.stillFormat = parseImageFormat(text);
        } else if (key == "stillQuality") {
            if (auto e = readUint(value, "stillQuality", 100, n)) return bad(*e);
            if (n < 1) return bad("\"stillQuality\" must be 1..100");
            s.stillQuality = static_cast<int>(n);
        } else if (key == "playing" || key == "loop" || key == "outline") {
            if (!value.is_bool()) return bad("\"" + std::string(key) + "\" must be true or false");
            (key == "playing" ? s.playing : key == "loop" ? s.loop : s.outline) = value.get_bool();
        } else if (key == "playDirection") {
            if (!value.is_int64() || (value.get_int64() != 1 && value.get_int64() != -1)) return bad("\"playDirection\" must be 1 or -1");
            s.playDirection = static_cast<int>(value.get_int64());
        } else if (key == "hiddenTypes") {
            const json::array* a = value.if_array();
            if (!a || a->size() > kMaxTypes) return bad("\"hiddenTypes\" must be an array of at most " + std::to_string(kMaxTypes) + " type names");
            std::vector<std::string> names;
            for (const json::value& name : *a) {
                if (auto e = readString(name, "hiddenTypes", 64, text)) return bad(*e);
                names.push_back(text);
            }
            s.hiddenTypes = std::move(names);
        } else if (key == "ambientOcclusion") {
            if (auto e = readChoice(value, "ambientOcclusion", {"off", "stills", "always"}, text)) return bad(*e);
            s.ambientOcclusion = parseAoMode(text);
        } else if (key == "look") {
            TypeLookParseResult look = readTypeLook(value);
            if (auto* e = std::get_if<std::string>(&look)) return bad(*e);
            s.look = std::get<TypeLook>(look);
        } else if (key == "clip") {
            ClipParseResult clip = readClip(value);
            if (auto* e = std::get_if<std::string>(&clip)) return bad(*e);
            s.clip = std::get<Clip>(clip);
        } else if (key == "highlight") {
            const json::array* a = value.if_array();
            if (!a || a->size() > kMaxHighlights) return bad("\"highlight\" must be an array of at most " + std::to_string(kMaxHighlights) + " particle ids");
            std::vector<std::uint32_t> ids;
            for (const json::value& id : *a) {
                if (auto e = readUint(id, "highlight", 0xfffffffeull, n)) return bad(*e);
                ids.push_back(static_cast<std::uint32_t>(n));
            }
            s.highlight = std::move(ids);
        } else if (key == "codecs") {
            std::vector<std::string> codecs;
            if (auto e = readCodecs(value, codecs)) return bad(*e);
            s.codecs = std::move(codecs);
        } else if (key == "maxKbps") {
            if (auto e = readUint(value, "maxKbps", kMaxKbps, n)) return bad(*e);
            s.maxKbps = static_cast<int>(n);
        } else return bad(unknownField("settings", key));
    }
    return ClientMessage{std::move(s)};
}

ParseResult parseAck(const json::object& o) {
    Ack a;
    bool have = false;
    for (const auto& [key, value] : o) {
        if (key == "type") continue;
        if (key == "frame") {
            if (auto e = readUint(value, "frame", UINT64_MAX, a.frame)) return bad(*e);
            have = true;
        } else return bad(unknownField("ack", key));
    }
    if (!have) return bad("an ack message needs \"frame\"");
    return ClientMessage{a};
}

ParseResult parsePick(const json::object& o) {
    Pick p;
    bool haveX = false, haveY = false, haveSeq = false;
    for (const auto& [key, value] : o) {
        if (key == "type") continue;
        if (key == "x" || key == "y") {
            double& v = key == "x" ? p.x : p.y;
            if (auto e = readNumber(value, key == "x" ? "x" : "y", 0.0, 1.0, v)) return bad(*e);
            (key == "x" ? haveX : haveY) = true;
        } else if (key == "seq") {
            if (auto e = readUint(value, "seq", UINT64_MAX, p.seq)) return bad(*e);
            haveSeq = true;
        } else return bad(unknownField("pick", key));
    }
    if (!haveX || !haveY || !haveSeq) return bad("a pick message needs \"x\", \"y\" and \"seq\"");
    // [0, 1]: a click on the image's last pixel row may round to 1; it is that row.
    return ClientMessage{p};
}

ParseResult parseKeyFrame(const json::object& o) {
    for (const auto& [key, value] : o)
        if (key != "type") return bad(unknownField("keyframe", key));
    return ClientMessage{KeyFrameRequest{}};
}

ParseResult parsePing(const json::object& o) {
    Ping p;
    for (const auto& [key, value] : o) {
        if (key == "type") continue;
        if (key == "t") {
            if (auto e = readNumber(value, "t", -1e300, 1e300, p.time)) return bad(*e);
        } else return bad(unknownField("ping", key));
    }
    return ClientMessage{p};
}

json::object boxJson(const Box3& b) {
    return json::object{{"lo", json::array{b.lo.x, b.lo.y, b.lo.z}}, {"hi", json::array{b.hi.x, b.hi.y, b.hi.z}}};
}

json::object datasetObject(const DatasetInfo& d) {
    json::array columns;
    for (const std::string& c : d.colourBy) columns.emplace_back(c);
    json::object o{{"name", d.name},           {"source", d.source}, {"particles", d.particles},
                   {"timesteps", d.timesteps}, {"bounds", boxJson(d.bounds)}, {"colourBy", std::move(columns)}};
    if (!d.steps.empty()) {
        json::array steps;
        for (std::uint64_t s : d.steps) steps.emplace_back(s);
        o["steps"] = std::move(steps);
    }
    if (!d.times.empty()) {
        json::array times;
        for (double t : d.times) times.emplace_back(t);
        o["times"] = std::move(times);
    }
    json::array types;
    for (const DatasetInfo::Type& t : d.types) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "#%02x%02x%02x", t.colour[0], t.colour[1], t.colour[2]);
        types.emplace_back(json::object{{"name", t.name}, {"colour", hex}});
    }
    o["types"] = std::move(types);
    if (d.following) o["following"] = true;
    if (!d.error.empty()) o["error"] = d.error;
    return o;
}

} // namespace

ParseResult parseClientMessage(std::string_view text, const Limits& limits) {
    if (text.size() > kMaxClientMessageBytes)
        return Error{ErrorCode::TooLarge, "message of " + std::to_string(text.size()) + " bytes; the limit is " + std::to_string(kMaxClientMessageBytes)};
    boost::system::error_code ec;
    json::parse_options options;
    options.max_depth = 8;
    // A fixed arena: parsing never allocates more than the message could need.
    unsigned char arena[4096];
    json::monotonic_resource resource(arena, sizeof arena);
    const json::value root = json::parse(json::string_view(text.data(), text.size()), ec, &resource, options);
    if (ec) return Error{ErrorCode::BadJson, "message is not valid JSON: " + ec.message()};
    const json::object* o = root.if_object();
    if (!o) return Error{ErrorCode::BadJson, "message must be a JSON object"};
    const json::value* type = o->if_contains("type");
    if (!type || !type->is_string()) return bad("message needs a string \"type\"");
    const json::string& t = type->get_string();
    if (t == "hello") return parseHello(*o);
    if (t == "camera") return parseCamera(*o);
    if (t == "viewport") return parseViewport(*o, limits);
    if (t == "settings") return parseSettings(*o);
    if (t == "ack") return parseAck(*o);
    if (t == "ping") return parsePing(*o);
    if (t == "pick") return parsePick(*o);
    if (t == "keyframe") return parseKeyFrame(*o);
    std::string name(t.data(), std::min<std::size_t>(t.size(), 32));
    return Error{ErrorCode::UnknownType, "unknown message type \"" + name + "\""};
}

std::string toJson(const Welcome& w) {
    json::array datasets, codecs;
    for (const DatasetInfo& d : w.datasets) datasets.emplace_back(datasetObject(d));
    for (const std::string& c : w.codecs) codecs.emplace_back(c);
    return json::serialize(json::object{{"type", "welcome"},
                                        {"session", w.session},
                                        {"datasets", std::move(datasets)},
                                        {"dataset", w.dataset},
                                        {"codecs", std::move(codecs)},
                                        {"maxWidth", w.limits.maxWidth},
                                        {"maxHeight", w.limits.maxHeight},
                                        {"renderer", w.renderer},
                                        {"engine", w.engine}});
}

std::string toJson(const PickResult& p) {
    json::object o{{"type", "pick"}, {"seq", p.seq}, {"hit", p.hit}, {"dataset", p.dataset}, {"timestep", p.timestep}};
    if (p.hit) {
        o["id"] = p.id;
        o["idKind"] = p.idIsFileId ? "id" : "index";
        o["typeName"] = p.typeName;
        o["position"] = json::array{p.position[0], p.position[1], p.position[2]};
        o["radius"] = p.radius;
        json::object values;
        for (const auto& [name, v] : p.values) {
            if (std::isfinite(v)) values[name] = v;
            else values[name] = nullptr;
        }
        o["values"] = std::move(values);
    }
    return json::serialize(o);
}

std::string toJson(const StatsMessage& s) {
    return json::serialize(json::object{{"type", "stats"},
                                        {"frame", s.frame},
                                        {"renderMs", s.renderMs},
                                        {"encodeMs", s.encodeMs},
                                        {"bytes", s.bytes},
                                        {"particles", s.particles},
                                        {"glyphsDrawn", s.glyphsDrawn},
                                        {"cellsVisiblePercent", s.cellsVisiblePercent},
                                        {"spheresTested", s.spheresTested},
                                        {"clipped", s.clipped},
                                        {"culling", cullingModeName(s.culling)},
                                        {"dataset", s.dataset},
                                        {"timestep", s.timestep},
                                        {"budgetKbps", s.budgetKbps},
                                        {"linkKbps", std::round(s.linkKbps)},
                                        {"colour", s.column.empty() ? json::value(nullptr)
                                                                    : json::value(json::object{{"column", s.column},
                                                                                               {"map", colourMapName(s.colourMap)},
                                                                                               {"range", json::array{s.colourLo, s.colourHi}}})}});
}

std::string toJson(const TimestepState& t) {
    json::object o{{"type", "timestep"}, {"dataset", t.dataset}, {"timestep", t.timestep}, {"state", t.failed ? "failed" : "loading"}};
    if (t.failed) o["message"] = t.message;
    return json::serialize(o);
}

std::string toJson(const Error& e) {
    return json::serialize(json::object{{"type", "error"}, {"code", errorCodeName(e.code)}, {"message", e.message}});
}

std::string pongJson(double time) { return json::serialize(json::object{{"type", "pong"}, {"t", time}}); }

std::string toJson(const DatasetInfo& d) { return json::serialize(datasetObject(d)); }

std::string toJson(const std::vector<DatasetInfo>& datasets) {
    json::array a;
    for (const DatasetInfo& d : datasets) a.emplace_back(datasetObject(d));
    return json::serialize(json::object{{"datasets", std::move(a)}});
}

std::string datasetsUpdateJson(const std::vector<DatasetInfo>& datasets) {
    json::array a;
    for (const DatasetInfo& d : datasets) a.emplace_back(datasetObject(d));
    return json::serialize(json::object{{"type", "datasets"}, {"datasets", std::move(a)}});
}

std::optional<std::string> timestepError(const DatasetInfo& info, std::uint64_t timestep) {
    if (timestep < info.timesteps) return std::nullopt;
    return "timestep " + std::to_string(timestep) + " of \"" + info.name + "\", which has " + std::to_string(info.timesteps);
}

std::optional<std::string> colourByError(const DatasetInfo& info, const std::string& column) {
    if (column.empty() || std::find(info.colourBy.begin(), info.colourBy.end(), column) != info.colourBy.end()) return std::nullopt;
    return "\"" + info.name + "\" has no column \"" + column + "\" to colour by";
}

} // namespace glyphcast::protocol