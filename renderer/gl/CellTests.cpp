#include "renderer/gl/CellTests.h"

#include "renderer/view/ShadingModel.h"
#include "renderer/gl/ShaderProgram.h"

#include <glm/vec4.hpp>

#include <algorithm>

namespace glyphcast::gl {

CellTests::CellTests()
    : boxProgram_(gl::buildProgram({"cell_box.vert", "empty.frag"}, view::shading::glslDefines())),
      testProgram_(gl::buildProgram({"cell_test.comp"}, view::shading::glslDefines())), boxView_(boxProgram_.id()), testView_(testProgram_.id()),
      boxLo_(glGetUniformLocation(boxProgram_.id(), "uBoxLo")), boxHi_(glGetUniformLocation(boxProgram_.id(), "uBoxHi")),
      testCount_(glGetUniformLocation(testProgram_.id(), "uCount")),
      emptyVao_(gl::VertexArray::create()) {}

void CellTests::issueQueries(const std::vector<RelativeBox>& boxes, const view::ViewParams& view) {
    while (queries_.size() < boxes.size()) queries_.push_back(gl::OcclusionQuery::create());
    alwaysVisible_.assign(boxes.size(), 0);
    boxView_.set(view, 0.0f);
    glUseProgram(boxProgram_.id());
    glBindVertexArray(emptyVao_.id());
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GEQUAL);  // reversed depth: nearer or level with the occluders passes
    glDepthMask(GL_FALSE);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);  // the bound G-buffer holds the pre-pass
    glDisable(GL_CULL_FACE);
    for (std::size_t i = 0; i < boxes.size(); ++i) {
        // A query counts covered pixel *centres*: a box smaller than a pixel on screen could
        // hold a visible splat and cover none. Grown by 0.75 px at its farthest corner, every
        // pixel the box touches has its centre inside (conservative rasterisation, by hand).
        float wMax = 0.0f, wMin = 1e30f;
        for (int k = 0; k < 8; ++k) {
            const glm::vec3 corner((k & 1) ? boxes[i].hi.x : boxes[i].lo.x, (k & 2) ? boxes[i].hi.y : boxes[i].lo.y, (k & 4) ? boxes[i].hi.z : boxes[i].lo.z);
            const float w = -(view.viewRotation * corner).z;
            wMax = std::max(wMax, w);
            wMin = std::min(wMin, w);
        }
        const float grow = 0.75f * 2.0f * wMax / (view.projScale.y * static_cast<float>(view.viewport.y)) * 1.01f;
        // Growing moves the box nearer too: should it reach the near plane, clipping would cut
        // away its front faces and the query would see only the far ones. Such a box is kept.
        alwaysVisible_[i] = wMin - 1.8f * grow <= view.nearPlane ? 1 : 0;
        if (alwaysVisible_[i]) continue;
        const glm::vec3 lo = boxes[i].lo - glm::vec3(grow), hi = boxes[i].hi + glm::vec3(grow);
        glProgramUniform3f(boxProgram_.id(), boxLo_, lo.x, lo.y, lo.z);
        glProgramUniform3f(boxProgram_.id(), boxHi_, hi.x, hi.y, hi.z);
        glBeginQuery(GL_ANY_SAMPLES_PASSED_CONSERVATIVE, queries_[i].id());
        glDrawArrays(GL_TRIANGLES, 0, 36);
        glEndQuery(GL_ANY_SAMPLES_PASSED_CONSERVATIVE);
    }
    glDepthMask(GL_TRUE);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glBindVertexArray(0);
    issued_ = boxes.size();
}

std::vector<std::uint8_t> CellTests::queryResults() {
    std::vector<std::uint8_t> visible(issued_);
    for (std::size_t i = 0; i < issued_; ++i) {
        if (alwaysVisible_[i]) {
            visible[i] = 1;
            continue;
        }
        GLuint passed = 0;
        glGetQueryObjectuiv(queries_[i].id(), GL_QUERY_RESULT, &passed);
        visible[i] = passed ? 1 : 0;
    }
    return visible;
}

std::vector<std::uint8_t> CellTests::testHzb(const std::vector<RelativeBox>& boxes, const view::ViewParams& view, const DepthPyramid& hzb) {
    std::vector<std::uint8_t> result(boxes.size(), 1);
    if (boxes.empty()) return result;
    if (boxes.size() > boxCapacity_) {
        boxCapacity_ = boxes.size() * 2;
        boxes_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(boxCapacity_ * 2 * sizeof(glm::vec4)), GL_DYNAMIC_STORAGE_BIT);
        visible_ = gl::makeBuffer(nullptr, static_cast<GLsizeiptr>(boxCapacity_ * sizeof(std::uint32_t)), GL_DYNAMIC_STORAGE_BIT);
    }
    std::vector<glm::vec4> packed;
    packed.reserve(boxes.size() * 2);
    for (const RelativeBox& b : boxes) {
        packed.emplace_back(b.lo, 0.0f);
        packed.emplace_back(b.hi, 0.0f);
    }
    glNamedBufferSubData(boxes_.id(), 0, static_cast<GLsizeiptr>(packed.size() * sizeof(glm::vec4)), packed.data());
    testView_.set(view, 0.0f);
    glProgramUniform1ui(testProgram_.id(), testCount_, static_cast<GLuint>(boxes.size()));
    hzb.bindFor(testProgram_.id());
    glUseProgram(testProgram_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, boxes_.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, visible_.id());
    glDispatchCompute(static_cast<GLuint>((boxes.size() + 63) / 64), 1, 1);
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    std::vector<std::uint32_t> flags(boxes.size());
    glGetNamedBufferSubData(visible_.id(), 0, static_cast<GLsizeiptr>(flags.size() * sizeof(std::uint32_t)), flags.data());
    for (std::size_t i = 0; i < flags.size(); ++i) result[i] = flags[i] ? 1 : 0;
    return result;
}

} // namespace glyphcast::gl