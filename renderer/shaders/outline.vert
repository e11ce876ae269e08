// The simulation cell's edges (DeferredShading, after shading): each vertex relative to the eye
// in the scene's frame (the CPU subtracts in double), into clip space with the glyphs' view;
// the view distance goes to the fragment for its depth test against the G-buffer.
#include "common.glsl"

layout(location = 0) in vec3 inRelative;
out float vW;

void main() {
    vec3 v = uViewRotation * inRelative;
    vW = -v.z;
    // x and y as the glyphs project them; z = near: the clip volume's z <= w keeps w >= near.
    gl_Position = vec4(v.xy * uProjScale, uNear, -v.z);
}
