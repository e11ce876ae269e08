#pragma once

// How a view draws the data's types (docs/RENDERING.md "Types"): every radius scaled, element
// types at their covalent radii instead of the file's (van der Waals for PDB, GRO and XYZ), and
// per-type colours and radii by name. Part of the view state the socket's settings, /api/render,
// /api/jobs and glyphcast-render take.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace boost::json {
class value;
}

namespace glyphcast::protocol {

struct TypeStyle {
    std::string name;                                   // a type of the data set (DatasetInfo::types)
    std::optional<std::array<std::uint8_t, 3>> colour;  // sRGB bytes
    std::optional<double> radius;                       // world units, before radiusScale
    bool operator==(const TypeStyle&) const = default;
};

// The radii element types are drawn with: as loaded (van der Waals where the loader names
// elements), or covalent (Cordero et al. 2008; types that name no element keep theirs).
enum class RadiusSet { File, Covalent };

struct TypeLook {
    double radiusScale = 1.0;  // every sphere's radius times this, 0.01..100
    RadiusSet radii = RadiusSet::File;
    std::vector<TypeStyle> styles;  // at most kMaxTypes, one a name
    bool plain() const { return radiusScale == 1.0 && radii == RadiusSet::File && styles.empty(); }
    bool operator==(const TypeLook&) const = default;
};

inline constexpr double kMinRadiusScale = 0.01, kMaxRadiusScale = 100.0;

// {"radiusScale": s, "radii": "file"|"covalent", "styles": [{"name": "O", "colour":
// "#rrggbb", "radius": r}, ...]}, every part optional (each style's but its name); null is the
// plain look. An error message names the field. Never throws.
using TypeLookParseResult = std::variant<TypeLook, std::string>;
TypeLookParseResult readTypeLook(const boost::json::value& v);
std::string typeLookToJson(const TypeLook& look);
std::string colourHex(const std::array<std::uint8_t, 3>& rgb);  // "#rrggbb"

} // namespace glyphcast::protocol
