#include "protocol/JsonValues.h"

#include <boost/json.hpp>

namespace glyphcast::protocol {

bool readVec3(const boost::json::value& v, glm::dvec3& out) {
    const boost::json::array* a = v.if_array();
    if (!a || a->size() != 3) return false;
    for (std::size_t i = 0; i < 3; ++i) {
        if (!(*a)[i].is_number()) return false;
        out[static_cast<int>(i)] = (*a)[i].to_number<double>();
    }
    return true;
}

} // namespace glyphcast::protocol