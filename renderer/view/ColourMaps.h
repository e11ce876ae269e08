#pragma once

// The colour maps a scalar column is shown with, for the CPU reference (colourOf); the shading
// pass has the same tables in renderer/shaders/colour_maps.glsl (a GL test compares them): viridis (perceptual, sequential),
// coolwarm (diverging, after Moreland's cool-to-warm: blue, grey at the middle, red) and
// categorical (the value's integer part picks one of the Tableau 10 colours the types use).
// NaN and Inf are grey in every map. GL-free.

#include "protocol/RenderOptions.h"

#include <glm/vec3.hpp>


namespace glyphcast::view {

using protocol::ColourMap;
using protocol::colourMapName;
using protocol::parseColourMap;

// The colour of `value` over [lo, hi] (sequential and diverging maps clamp to the ends; lo == hi
// gives the middle), in [0, 1] per channel.
glm::dvec3 colourOf(ColourMap map, double value, double lo, double hi);

} // namespace glyphcast::view
