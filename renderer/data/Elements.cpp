#include "renderer/data/Elements.h"

#include "renderer/data/ParticleSet.h"

#include <array>
#include <algorithm>
#include <cctype>

namespace glyphcast::data {
namespace {

constexpr glm::u8vec4 rgb(unsigned c) {
    return {static_cast<unsigned char>(c >> 16), static_cast<unsigned char>(c >> 8), static_cast<unsigned char>(c), 255};
}

constexpr std::array<ElementInfo, 48> kElements = {{
    {"H", 1.20f, rgb(0xffffff)},  {"He", 1.40f, rgb(0xd9ffff)}, {"Li", 1.82f, rgb(0xcc80ff)},
    {"Be", 1.53f, rgb(0xc2ff00)}, {"B", 1.92f, rgb(0xffb5b5)},  {"C", 1.70f, rgb(0x909090)},
    {"N", 1.55f, rgb(0x3050f8)},  {"O", 1.52f, rgb(0xff0d0d)},  {"F", 1.47f, rgb(0x90e050)},
    {"Ne", 1.54f, rgb(0xb3e3f5)}, {"Na", 2.27f, rgb(0xab5cf2)}, {"Mg", 1.73f, rgb(0x8aff00)},
    {"Al", 1.84f, rgb(0xbfa6a6)}, {"Si", 2.10f, rgb(0xf0c8a0)}, {"P", 1.80f, rgb(0xff8000)},
    {"S", 1.80f, rgb(0xffff30)},  {"Cl", 1.75f, rgb(0x1ff01f)}, {"Ar", 1.88f, rgb(0x80d1e3)},
    {"K", 2.75f, rgb(0x8f40d4)},  {"Ca", 2.31f, rgb(0x3dff00)}, {"Ti", 2.11f, rgb(0xbfc2c7)},
    {"Cr", 2.06f, rgb(0x8a99c7)}, {"Mn", 2.05f, rgb(0x9c7ac7)}, {"Fe", 2.04f, rgb(0xe06633)},
    {"Co", 2.00f, rgb(0xf090a0)}, {"Ni", 1.63f, rgb(0x50d050)}, {"Cu", 1.40f, rgb(0xc88033)},
    {"Zn", 1.39f, rgb(0x7d80b0)}, {"Ga", 1.87f, rgb(0xc28f8f)}, {"Ge", 2.11f, rgb(0x668f8f)},
    {"As", 1.85f, rgb(0xbd80e3)}, {"Se", 1.90f, rgb(0xffa100)}, {"Br", 1.85f, rgb(0xa62929)},
    {"Kr", 2.02f, rgb(0x5cb8d1)}, {"Rb", 3.03f, rgb(0x702eb0)}, {"Sr", 2.49f, rgb(0x00ff00)},
    {"Zr", 2.23f, rgb(0x94e0e0)}, {"Mo", 2.17f, rgb(0x54b5b5)}, {"Ag", 1.72f, rgb(0xc0c0c0)},
    {"Cd", 1.58f, rgb(0xffd98f)}, {"Sn", 2.17f, rgb(0x668080)}, {"I", 1.98f, rgb(0x940094)},
    {"Xe", 2.16f, rgb(0x429eb0)}, {"Cs", 3.43f, rgb(0x57178f)}, {"W", 2.18f, rgb(0x2194d6)},
    {"Pt", 1.75f, rgb(0xd0d0e0)}, {"Au", 1.66f, rgb(0xffd123)}, {"Pb", 2.02f, rgb(0x575961)},
}};

// Covalent radii (A) of the elements above, in their order: Cordero et al., "Covalent radii
// revisited", Dalton Trans. 2008 (C sp3; Mn, Fe, Co low spin).
constexpr std::array<float, 48> kCovalent = {
    0.31f, 0.28f, 1.28f, 0.96f, 0.84f, 0.76f, 0.71f, 0.66f, 0.57f, 0.58f, 1.66f, 1.41f, 1.21f, 1.11f, 1.07f, 1.05f,
    1.02f, 1.06f, 2.03f, 1.76f, 1.60f, 1.39f, 1.39f, 1.32f, 1.26f, 1.24f, 1.32f, 1.22f, 1.22f, 1.20f, 1.19f, 1.20f,
    1.20f, 1.16f, 2.20f, 1.95f, 1.75f, 1.54f, 1.45f, 1.44f, 1.39f, 1.39f, 1.40f, 2.44f, 1.62f, 1.36f, 1.36f, 1.46f,
};

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i])))
            return false;
    return true;
}

} // namespace

std::optional<ElementInfo> findElement(std::string_view symbol) {
    for (const ElementInfo& e : kElements)
        if (equalsIgnoreCase(e.symbol, symbol)) return e;
    return std::nullopt;
}

std::optional<float> covalentRadiusAngstrom(std::string_view symbol) {
    for (std::size_t k = 0; k < kElements.size(); ++k)
        if (equalsIgnoreCase(kElements[k].symbol, symbol)) return kCovalent[k];
    return std::nullopt;
}

std::vector<ParticleType> restyledTypes(const std::vector<ParticleType>& types, const protocol::TypeLook& look) {
    std::vector<ParticleType> out = types;
    for (ParticleType& t : out) {
        if (look.radii == protocol::RadiusSet::Covalent) {
            const auto e = findElement(t.name);
            const auto covalent = covalentRadiusAngstrom(t.name);
            if (e && covalent) t.radius *= *covalent / e->vdwRadiusAngstrom;  // the loaded radius's units carry over
        }
        for (const protocol::TypeStyle& s : look.styles) {
            if (s.name != t.name) continue;
            if (s.colour) t.colour = glm::u8vec4((*s.colour)[0], (*s.colour)[1], (*s.colour)[2], 255);
            if (s.radius) t.radius = static_cast<float>(*s.radius);
        }
        t.radius = static_cast<float>(t.radius * look.radiusScale);
    }
    return out;
}

std::optional<ElementInfo> elementFromAtomName(std::string_view name) {
    std::size_t i = 0;
    while (i < name.size() && !std::isalpha(static_cast<unsigned char>(name[i]))) ++i;  // "1HB"
    std::size_t j = i;
    while (j < name.size() && std::isalpha(static_cast<unsigned char>(name[j]))) ++j;
    const std::string_view letters = name.substr(i, j - i);
    if (letters.empty()) return std::nullopt;
    // Protein and water atom names start with their element's single letter (CA, CB, OW,
    // HW1, NZ); only names that are exactly a two-letter symbol are read as one (CL, FE, ZN).
    if (letters.size() == 2) {
        static constexpr std::string_view twoLetterIons[] = {"CL", "NA", "MG", "ZN", "FE", "CU", "BR", "MN", "AU", "AG", "LI"};
        for (std::string_view ion : twoLetterIons)
            if (equalsIgnoreCase(letters, ion)) return findElement(letters);
    }
    if (auto e = findElement(letters.substr(0, 1))) return e;
    return findElement(letters.substr(0, std::min<std::size_t>(letters.size(), 2)));
}

ParticleType typeForElementName(std::string_view name, std::size_t index, float lengthScale) {
    ParticleType t;
    t.name = std::string(name);
    if (auto e = findElement(name)) {
        t.radius = e->vdwRadiusAngstrom * lengthScale;
        t.colour = e->colour;
    } else {
        t.radius = 1.5f * lengthScale;
        t.colour = categoricalColour(index);
    }
    return t;
}

} // namespace glyphcast::data