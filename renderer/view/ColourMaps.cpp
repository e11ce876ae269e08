#include "renderer/view/ColourMaps.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace glyphcast::view {
namespace {

// A polynomial fit of matplotlib's viridis (Matt Zucker's, public domain), t in [0, 1].
constexpr double kViridis[7][3] = {
    {0.2777273272234177, 0.005407344544966578, 0.3340998053353061}, {0.1050930431085774, 1.404613529898575, 1.384590162594685},
    {-0.3308618287255563, 0.214847559468213, 0.09509516302823659}, {-4.634230498983486, -5.799100973351585, -19.33244095627987},
    {6.228269936347081, 14.17993336680509, 56.69055260068105},    {4.776384997670288, -13.74514537774601, -65.35303263337234},
    {-5.435455855934631, 4.645852612178535, 26.3124352495832}};

// Cool to warm, linear between five samples of Moreland's map (t = 0, 1/4, 1/2, 3/4, 1).
constexpr double kCoolwarm[5][3] = {{0.230, 0.299, 0.754}, {0.552, 0.690, 0.996}, {0.865, 0.865, 0.865}, {0.958, 0.604, 0.482}, {0.706, 0.016, 0.150}};

// Tableau 10, as data::categoricalColour gives the types.
constexpr std::array<unsigned, 10> kCategorical = {0x4e79a7, 0xf28e2b, 0xe15759, 0x76b7b2, 0x59a14f, 0xedc948, 0xb07aa1, 0xff9da7, 0x9c755f, 0xbab0ac};

constexpr double kGrey = 0.5;

glm::dvec3 viridis(double t) {
    glm::dvec3 c(kViridis[6][0], kViridis[6][1], kViridis[6][2]);
    for (int k = 5; k >= 0; --k) c = glm::dvec3(kViridis[k][0], kViridis[k][1], kViridis[k][2]) + t * c;
    return c;
}

glm::dvec3 coolwarm(double t) {
    const double x = std::clamp(t, 0.0, 1.0) * 4.0;
    const int i = std::min(static_cast<int>(x), 3);
    const double f = x - i;
    const glm::dvec3 a(kCoolwarm[i][0], kCoolwarm[i][1], kCoolwarm[i][2]), b(kCoolwarm[i + 1][0], kCoolwarm[i + 1][1], kCoolwarm[i + 1][2]);
    return a + (b - a) * f;
}

} // namespace

glm::dvec3 colourOf(ColourMap map, double value, double lo, double hi) {
    if (!std::isfinite(value)) return glm::dvec3(kGrey);
    if (map == ColourMap::Categorical) {
        const double k = std::fmod(std::floor(value), 10.0);
        const unsigned c = kCategorical[static_cast<std::size_t>(k < 0 ? k + 10.0 : k)];
        return glm::dvec3((c >> 16) & 0xff, (c >> 8) & 0xff, c & 0xff) / 255.0;
    }
    const double range = hi - lo;
    const double t = range > 0 ? std::clamp((value - lo) / range, 0.0, 1.0) : 0.5;
    return map == ColourMap::Coolwarm ? coolwarm(t) : viridis(t);
}

} // namespace glyphcast::view
