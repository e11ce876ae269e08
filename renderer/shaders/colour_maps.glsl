// The colour maps of a scalar column in the shading pass: the same tables as
// renderer/view/ColourMaps.cpp (the CPU reference's), which a GL test holds them to. Map 0
// viridis (a polynomial fit of matplotlib's, Matt Zucker's, public domain), 1 coolwarm (linear
// between five samples of Moreland's cool to warm), 2 categorical (the value's integer part,
// mod 10, picks a Tableau 10 colour). NaN and Inf are grey.

vec3 viridisMap(float t) {
    vec3 c = vec3(-5.435455855934631, 4.645852612178535, 26.3124352495832);
    c = vec3(4.776384997670288, -13.74514537774601, -65.35303263337234) + t * c;
    c = vec3(6.228269936347081, 14.17993336680509, 56.69055260068105) + t * c;
    c = vec3(-4.634230498983486, -5.799100973351585, -19.33244095627987) + t * c;
    c = vec3(-0.3308618287255563, 0.214847559468213, 0.09509516302823659) + t * c;
    c = vec3(0.1050930431085774, 1.404613529898575, 1.384590162594685) + t * c;
    c = vec3(0.2777273272234177, 0.005407344544966578, 0.3340998053353061) + t * c;
    return c;
}

const vec3 kCoolwarm[5] = vec3[5](vec3(0.23, 0.299, 0.754), vec3(0.552, 0.69, 0.996), vec3(0.865, 0.865, 0.865), vec3(0.958, 0.604, 0.482), vec3(0.706, 0.016, 0.15));

vec3 coolwarmMap(float t) {
    float x = clamp(t, 0.0, 1.0) * 4.0;
    int i = min(int(x), 3);
    return mix(kCoolwarm[i], kCoolwarm[i + 1], x - float(i));
}

const uint kCategorical[10] = uint[10](0x4e79a7u, 0xf28e2bu, 0xe15759u, 0x76b7b2u, 0x59a14fu, 0xedc948u, 0xb07aa1u, 0xff9da7u, 0x9c755fu, 0xbab0acu);

vec3 colourMap(int map, float value, vec2 range) {
    if (isnan(value) || isinf(value)) return vec3(0.5);
    if (map == 2) {
        uint c = kCategorical[clamp(int(mod(floor(value), 10.0)), 0, 9)];
        return vec3(float((c >> 16u) & 255u), float((c >> 8u) & 255u), float(c & 255u)) / 255.0;
    }
    float span = range.y - range.x;
    float t = span > 0.0 ? clamp((value - range.x) / span, 0.0, 1.0) : 0.5;
    return map == 1 ? coolwarmMap(t) : viridisMap(t);
}
