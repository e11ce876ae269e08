#pragma once

#include "renderer/view/ViewParams.h"
#include "renderer/gl/DepthPyramid.h"
#include "renderer/gl/GlObjects.h"
#include "renderer/gl/ViewUniforms.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <vector>

namespace glyphcast::gl {

// Stage 2: which of the given cell boxes (relative to the eye, in front of the near plane) may
// be visible. Two methods: hardware occlusion queries against the pre-pass depth (as in the
// excerpt; ~20-40 us each on llvmpipe) or every box against the HZB in one compute dispatch.
// Render thread only.
class CellTests {
public:
    CellTests();  // throws GlError

    struct RelativeBox {
        glm::vec3 lo, hi;
    };

    // Issues the queries against the bound framebuffer's depth (the pre-pass), writing no
    // colour. Results come from queryResults().
    void issueQueries(const std::vector<RelativeBox>& boxes, const view::ViewParams& view);
    // Reads the query results (waits for the GPU).
    std::vector<std::uint8_t> queryResults();

    // Tests against the HZB and returns the flags (waits for the GPU).
    std::vector<std::uint8_t> testHzb(const std::vector<RelativeBox>& boxes, const view::ViewParams& view, const DepthPyramid& hzb);

private:
    gl::Program boxProgram_, testProgram_;
    ViewUniforms boxView_, testView_;
    GLint boxLo_, boxHi_, testCount_;
    gl::VertexArray emptyVao_;
    std::vector<gl::OcclusionQuery> queries_;
    std::vector<std::uint8_t> alwaysVisible_;  // boxes that got no query
    std::size_t issued_ = 0;
    gl::Buffer boxes_, visible_;
    std::size_t boxCapacity_ = 0;
};

} // namespace glyphcast::gl