#pragma once

#include "protocol/TypeLook.h"

#include <glm/vec4.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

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

// The element's covalent radius (Cordero et al. 2008), by symbol.
std::optional<float> covalentRadiusAngstrom(std::string_view symbol);

struct ParticleType;
// The types as a view with `look` draws them: element types (named by their symbol) at their
// covalent radii with RadiusSet::Covalent (the loaded radius times covalent over van der
// Waals, so a file's units carry over), each style's colour and radius by name, and every
// radius times look.radiusScale. Particles' own radii are scaled where they are drawn.
std::vector<ParticleType> restyledTypes(const std::vector<ParticleType>& types, const protocol::TypeLook& look);

// A type named after an element: its vdW radius (times `lengthScale`: 0.1 for nm) and colour;
// an unknown name gets 1.5 A and a categorical colour by `index`.
ParticleType typeForElementName(std::string_view name, std::size_t index, float lengthScale);

} // namespace glyphcast::data