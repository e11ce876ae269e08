// Shared by the glyph shaders. View space: the eye at the origin looking along -z; "w" is the
// distance along the view direction (w = -z). Depth is reversed and infinite: depth = near / w,
// 1 at the near plane, approaching 0 far away (float depth buffer, GL_GREATER).

layout(std140, binding = 0) uniform TypeTable {
    vec4 typeColourRadius[256];  // rgb colour, radius in w
};

uniform vec3 uEyeHigh;        // the eye, split into two floats so that eye == hi + lo exactly
uniform vec3 uEyeLow;         //   as a double; (p - hi) - lo keeps precision far from the origin
uniform mat3 uViewRotation;
uniform vec2 uProjScale;      // (1 / (aspect tan(fov/2)), 1 / tan(fov/2))
uniform vec2 uViewport;       // pixels
uniform float uNear;

float reversedDepth(float w) { return uNear / w; }

vec3 shade(vec3 base, float nDotV) {
    float d = max(nDotV, 0.0);
    return base * (K_AMBIENT + K_DIFFUSE * d) + vec3(K_SPECULAR * pow(d, K_SHININESS));
}

// The mean of shade() over a sphere's projected disc (for a distant sphere n.v = cos(theta), and
// the disc-area mean of cos^k is 2 / (k + 2)): the flat colour that best stands in for the
// ray-cast sphere when it covers a single pixel.
vec3 shadeSplat(vec3 base) {
    return base * (K_AMBIENT + K_DIFFUSE * (2.0 / 3.0)) + vec3(K_SPECULAR * 2.0 / (K_SHININESS + 2.0));
}

// A polynomial fit of matplotlib's viridis (Matt Zucker's, public domain), t in [0, 1].
vec3 viridis(float t) {
    const vec3 c0 = vec3(0.2777273272234177, 0.005407344544966578, 0.3340998053353061);
    const vec3 c1 = vec3(0.1050930431085774, 1.404613529898575, 1.384590162594685);
    const vec3 c2 = vec3(-0.3308618287255563, 0.214847559468213, 0.09509516302823659);
    const vec3 c3 = vec3(-4.634230498983486, -5.799100973351585, -19.33244095627987);
    const vec3 c4 = vec3(6.228269936347081, 14.17993336680509, 56.69055260068105);
    const vec3 c5 = vec3(4.776384997670288, -13.74514537774601, -65.35303263337234);
    const vec3 c6 = vec3(-5.435455855934631, 4.645852612178535, 26.3124352495832);
    return c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6)))));
}
