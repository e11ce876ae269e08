#pragma once

#include <string>

namespace glyphcast::gl {

struct EglOptions {
    int device = -1;     // index into the EGL devices; -1 picks a hardware device if any
    // With device -1: the k-th hardware device, k = this modulo their count (an MPI rank's local
    // rank: the ranks of a GPU node take its GPUs in turn); -1 the first.
    int hardwareIndex = -1;
    bool debug = false;  // KHR_debug context with messages on stderr (on in debug builds)
};

// A headless OpenGL 4.5 core context: EGL device platform first (a hardware device is
// preferred over Mesa's software one), then Mesa's surfaceless platform. No default
// framebuffer: render into FBOs. The creating thread owns it and makes it current; all GL
// calls must come from that thread (the render thread).
class EglContext {
public:
    explicit EglContext(const EglOptions& options = {});  // throws GlError
    ~EglContext();
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    void makeCurrent();  // render thread only

    const std::string& renderer() const { return renderer_; }
    const std::string& version() const { return version_; }
    const std::string& platform() const { return platform_; }  // "device N" or "surfaceless"
    bool software() const { return software_; }

    // The devices EGL offers, one line each, for --list-devices.
    static std::string describeDevices();

private:
    void* display_ = nullptr;
    void* context_ = nullptr;
    std::string renderer_, version_, platform_;
    bool software_ = false;
};

} // namespace glyphcast::gl