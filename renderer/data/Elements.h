#pragma once

#include <glm/vec4.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace glyphcast::data {

struct ElementInfo {
    std::string_view symbol;
    float vdwRadiusAngstrom;  // Bondi (1964) where he gives one, else Alvarez (2013)
    glm::u8vec4 colour;       // Jmol's CPK colours
};

// Case-insensitive lookup by symbol ("Cu", "CL", "fe").
std::optional<ElementInfo> findElement(std::string_view symbol);

// Guesses the element of an atom name as written in PDB or GROMACS files ("CA" in residue
// context is carbon alpha, "OW" is water oxygen, "1HB" is hydrogen): the leading letters,
// trying two-letter symbols only when the name is not a common protein atom name.
std::optional<ElementInfo> elementFromAtomName(std::string_view atomName);

// A type named after an element: its vdW radius (times `lengthScale`: 0.1 for nm) and colour;
// an unknown name gets 1.5 A and a categorical colour by `index`.
struct ParticleType;
ParticleType typeForElementName(std::string_view name, std::size_t index, float lengthScale);

} // namespace glyphcast::data