#include "protocol/TypeLook.h"

#include <boost/json.hpp>

#include <cmath>
#include <cstdio>

namespace glyphcast::protocol {

namespace json = boost::json;

namespace {

std::optional<std::array<std::uint8_t, 3>> parseHex(std::string_view s) {
    if (s.size() != 7 || s[0] != '#') return std::nullopt;
    std::array<std::uint8_t, 3> rgb{};
    for (int k = 0; k < 3; ++k) {
        int v = 0;
        for (int d = 0; d < 2; ++d) {
            const char c = s[1 + 2 * k + d];
            const int x = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
            if (x < 0) return std::nullopt;
            v = v * 16 + x;
        }
        rgb[k] = static_cast<std::uint8_t>(v);
    }
    return rgb;
}

} // namespace

std::string colourHex(const std::array<std::uint8_t, 3>& rgb) {
    char text[8];
    std::snprintf(text, sizeof text, "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
    return text;
}

namespace {

std::variant<std::vector<TypeStyle>, std::string> readTypeStyles(const json::value& v) {
    const json::array* a = v.if_array();
    if (!a || a->size() > 256) return std::string("\"look.styles\" must be an array of at most 256 {\"name\", \"colour\", \"radius\"}");
    std::vector<TypeStyle> styles;
    for (const json::value& item : *a) {
        const json::object* o = item.if_object();
        if (!o) return std::string("\"look.styles\" must hold objects {\"name\", \"colour\", \"radius\"}");
        TypeStyle s;
        bool haveName = false;
        for (const auto& [key, value] : *o) {
            if (key == "name") {
                const json::string* n = value.if_string();
                if (!n || n->empty() || n->size() > 64) return std::string("\"look.styles\": a name must be a string of 1..64 characters");
                s.name = std::string(*n);
                haveName = true;
            } else if (key == "colour" || key == "color") {
                const json::string* c = value.if_string();
                const auto rgb = c ? parseHex(*c) : std::nullopt;
                if (!rgb) return std::string("\"look.styles\": a colour must be \"#rrggbb\"");
                s.colour = *rgb;
            } else if (key == "radius") {
                const double r = value.is_number() ? value.to_number<double>() : -1.0;
                if (!(r > 0.0) || !std::isfinite(r) || r > 1e6) return std::string("\"look.styles\": a radius must be a number in (0, 1e6]");
                s.radius = r;
            } else return "unknown field \"" + std::string(key) + "\" in \"look.styles\"";
        }
        if (!haveName) return std::string("\"look.styles\": every entry needs a \"name\"");
        for (const TypeStyle& other : styles)
            if (other.name == s.name) return "\"look.styles\" names \"" + s.name + "\" twice";
        styles.push_back(std::move(s));
    }
    return styles;
}

} // namespace

TypeLookParseResult readTypeLook(const json::value& v) {
    TypeLook look;
    if (v.is_null()) return look;
    const json::object* o = v.if_object();
    if (!o) return std::string("\"look\" must be an object {\"radiusScale\", \"radii\", \"styles\"} or null");
    for (const auto& [key, value] : *o) {
        if (key == "radiusScale") {
            const double s = value.is_number() ? value.to_number<double>() : 0.0;
            if (!(s >= kMinRadiusScale && s <= kMaxRadiusScale)) return std::string("\"look.radiusScale\" must be a number in 0.01..100");
            look.radiusScale = s;
        } else if (key == "radii") {
            const json::string* r = value.if_string();
            if (!r || (*r != "file" && *r != "covalent")) return std::string("\"look.radii\" must be \"file\" or \"covalent\"");
            look.radii = *r == "covalent" ? RadiusSet::Covalent : RadiusSet::File;
        } else if (key == "styles") {
            auto styles = readTypeStyles(value);
            if (auto* e = std::get_if<std::string>(&styles)) return *e;
            look.styles = std::move(std::get<std::vector<TypeStyle>>(styles));
        } else return "unknown field \"" + std::string(key) + "\" in \"look\"";
    }
    return look;
}

std::string typeLookToJson(const TypeLook& look) {
    if (look.plain()) return "null";
    json::array a;
    for (const TypeStyle& s : look.styles) {
        json::object o{{"name", s.name}};
        if (s.colour) o["colour"] = colourHex(*s.colour);
        if (s.radius) o["radius"] = *s.radius;
        a.push_back(std::move(o));
    }
    return json::serialize(json::object{{"radiusScale", look.radiusScale}, {"radii", look.radii == RadiusSet::Covalent ? "covalent" : "file"}, {"styles", std::move(a)}});
}

} // namespace glyphcast::protocol
