#pragma once

#include <epoxy/gl.h>

#include <algorithm>
#include <cstddef>

namespace glyphcast::gl {

// Dispatches one invocation per element in workgroups of `groupSize`, in slices of at most
// 65535 workgroups (more would silently do nothing), telling each slice its first element.
template <class SetFirst>
void dispatchSliced(std::size_t count, std::size_t groupSize, SetFirst setFirst) {
    constexpr std::size_t kMaxGroups = 65535;
    for (std::size_t first = 0; first < count; first += groupSize * kMaxGroups) {
        setFirst(static_cast<GLuint>(first));
        glDispatchCompute(static_cast<GLuint>(std::min(kMaxGroups, (count - first + groupSize - 1) / groupSize)), 1, 1);
    }
}

} // namespace glyphcast::gl