#pragma once

// GL-free, so that code which only names it (the server's timestep cache) stays so.

namespace glyphcast::gl {

// Where a scene's particle arrays live for drawing: in GPU buffers (the GL path), or on the host
// only (the CPU renderer, which reads the host arrays through its SphereTree: no GPU copy).
enum class Residency { Gpu, Host };

} // namespace glyphcast::gl
