#pragma once

#include <stdexcept>
#include <string>

namespace glyphcast::gl {

// An expected failure of GL setup: no EGL display, no OpenGL 4.5, a shader that does not
// compile. main() and the HTTP boundary turn it into a message.
class GlError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

} // namespace glyphcast::gl