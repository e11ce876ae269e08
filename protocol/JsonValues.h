#pragma once

// Small readers of JSON values shared by the protocol's parsers (camera JSON, camera paths).
// Internal to protocol/.

#include <boost/json/value.hpp>
#include <glm/vec3.hpp>

namespace glyphcast::protocol {

// A JSON array of exactly three numbers into `out`; false (and `out` unspecified) for anything
// else. Whether the numbers must be finite is the caller's to say.
bool readVec3(const boost::json::value& v, glm::dvec3& out);

} // namespace glyphcast::protocol