#pragma once

// Move-only owners of GL object names, with an explicit empty state (id() == 0) and
// release(). Render thread only: the context that created a name must be current when it is
// destroyed.

#include <epoxy/gl.h>

#include <utility>

namespace glyphcast::gl {

template <class Traits>
class Handle {
public:
    Handle() = default;
    static Handle create() {
        Handle h;
        h.id_ = Traits::create();
        return h;
    }
    explicit Handle(GLuint adopt) : id_(adopt) {}
    Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, 0)) {}
    Handle& operator=(Handle&& other) noexcept {
        if (this != &other) {
            reset();
            id_ = std::exchange(other.id_, 0);
        }
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    ~Handle() { reset(); }

    GLuint id() const { return id_; }
    explicit operator bool() const { return id_ != 0; }
    // Gives up ownership without deleting.
    GLuint release() { return std::exchange(id_, 0); }
    void reset() {
        if (id_) Traits::destroy(id_);
        id_ = 0;
    }

private:
    GLuint id_ = 0;
};

struct BufferTraits {
    static GLuint create() { GLuint id = 0; glCreateBuffers(1, &id); return id; }
    static void destroy(GLuint id) { glDeleteBuffers(1, &id); }
};
struct VertexArrayTraits {
    static GLuint create() { GLuint id = 0; glCreateVertexArrays(1, &id); return id; }
    static void destroy(GLuint id) { glDeleteVertexArrays(1, &id); }
};
struct FramebufferTraits {
    static GLuint create() { GLuint id = 0; glCreateFramebuffers(1, &id); return id; }
    static void destroy(GLuint id) { glDeleteFramebuffers(1, &id); }
};
struct ProgramTraits {
    static GLuint create() { return glCreateProgram(); }
    static void destroy(GLuint id) { glDeleteProgram(id); }
};
struct ShaderTraits {
    static void destroy(GLuint id) { glDeleteShader(id); }
};
template <GLenum Target>
struct TextureTraits {
    static GLuint create() { GLuint id = 0; glCreateTextures(Target, 1, &id); return id; }
    static void destroy(GLuint id) { glDeleteTextures(1, &id); }
};
template <GLenum Target>
struct QueryTraits {
    static GLuint create() { GLuint id = 0; glCreateQueries(Target, 1, &id); return id; }
    static void destroy(GLuint id) { glDeleteQueries(1, &id); }
};

using Buffer = Handle<BufferTraits>;
using VertexArray = Handle<VertexArrayTraits>;
using Framebuffer = Handle<FramebufferTraits>;
using Program = Handle<ProgramTraits>;
using Shader = Handle<ShaderTraits>;
using Texture2D = Handle<TextureTraits<GL_TEXTURE_2D>>;
using Texture1D = Handle<TextureTraits<GL_TEXTURE_1D>>;
using TimerQuery = Handle<QueryTraits<GL_TIME_ELAPSED>>;
using TimestampQuery = Handle<QueryTraits<GL_TIMESTAMP>>;
using OcclusionQuery = Handle<QueryTraits<GL_ANY_SAMPLES_PASSED_CONSERVATIVE>>;

// An immutable buffer (glNamedBufferStorage) holding `bytes` from `data`.
Buffer makeBuffer(const void* data, GLsizeiptr bytes, GLbitfield flags = 0);

} // namespace glyphcast::gl