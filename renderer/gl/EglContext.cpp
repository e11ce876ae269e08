#include "renderer/gl/EglContext.h"

#include "renderer/gl/GlError.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstdio>
#include <cstring>
#include <vector>

namespace glyphcast::gl {
namespace {

bool hasExtension(const char* list, const char* name) {
    if (!list) return false;
    const std::size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)); p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

std::vector<EGLDeviceEXT> queryDevices() {
    const char* clientExts = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!hasExtension(clientExts, "EGL_EXT_device_enumeration") && !hasExtension(clientExts, "EGL_EXT_device_base")) return {};
    auto queryDevicesFn = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    if (!queryDevicesFn) return {};
    EGLint count = 0;
    if (!queryDevicesFn(0, nullptr, &count) || count <= 0) return {};
    std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
    queryDevicesFn(count, devices.data(), &count);
    devices.resize(static_cast<std::size_t>(count));
    return devices;
}

bool isSoftwareDevice(EGLDeviceEXT device) {
    auto queryString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    return queryString && hasExtension(queryString(device, EGL_EXTENSIONS), "EGL_MESA_device_software");
}

void GLAPIENTRY debugCallback(GLenum, GLenum type, GLuint, GLenum severity, GLsizei, const GLchar* message, const void*) {
    if (severity == GL_DEBUG_SEVERITY_NOTIFICATION) return;
    std::fprintf(stderr, "glyphcast GL %s: %s\n", type == GL_DEBUG_TYPE_ERROR ? "error" : "debug", message);
}

} // namespace

EglContext::EglContext(const EglOptions& options) {
    EGLDisplay display = EGL_NO_DISPLAY;
    const std::vector<EGLDeviceEXT> devices = queryDevices();
    if (options.device >= 0) {
        if (static_cast<std::size_t>(options.device) >= devices.size())
            throw GlError("EGL device " + std::to_string(options.device) + " does not exist (" + std::to_string(devices.size()) + " found)");
        display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[static_cast<std::size_t>(options.device)], nullptr);
        platform_ = "device " + std::to_string(options.device);
    } else if (!devices.empty()) {
        std::vector<std::size_t> hardware;
        for (std::size_t i = 0; i < devices.size(); ++i)
            if (!isSoftwareDevice(devices[i])) hardware.push_back(i);
        std::size_t pick = 0;
        if (!hardware.empty()) pick = hardware[options.hardwareIndex > 0 ? static_cast<std::size_t>(options.hardwareIndex) % hardware.size() : 0];
        display = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[pick], nullptr);
        platform_ = "device " + std::to_string(pick);
    }
    EGLint major = 0, minor = 0;
    if (display != EGL_NO_DISPLAY && !eglInitialize(display, &major, &minor)) display = EGL_NO_DISPLAY;
    if (display == EGL_NO_DISPLAY && options.device < 0) {
        display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        platform_ = "surfaceless";
        if (display != EGL_NO_DISPLAY && !eglInitialize(display, &major, &minor)) display = EGL_NO_DISPLAY;
    }
    if (display == EGL_NO_DISPLAY)
        throw GlError("no EGL display: neither an EGL device nor Mesa's surfaceless platform initialised "
                      "(install libegl-mesa0 and libgl1-mesa-dri, or an NVIDIA driver)");
    display_ = display;

    const char* displayExts = eglQueryString(display, EGL_EXTENSIONS);
    if (!hasExtension(displayExts, "EGL_KHR_surfaceless_context")) {
        eglTerminate(display);
        throw GlError("EGL display lacks EGL_KHR_surfaceless_context (needed to render without a window)");
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        eglTerminate(display);
        throw GlError("EGL cannot bind the desktop OpenGL API");
    }
#ifndef NDEBUG
    const bool debug = true;
#else
    const bool debug = options.debug;
#endif
    const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                 EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_CONTEXT_OPENGL_DEBUG, debug ? EGL_TRUE : EGL_FALSE, EGL_NONE};
    // Mesa offers config-less contexts; where a driver does not, any desktop-GL config will do,
    // since we never draw to an EGL surface.
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!hasExtension(displayExts, "EGL_KHR_no_config_context")) {
        const EGLint configAttributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
        EGLint found = 0;
        if (!eglChooseConfig(display, configAttributes, &config, 1, &found) || found < 1) {
            eglTerminate(display);
            throw GlError("EGL display offers neither config-less contexts nor a desktop OpenGL config");
        }
    }
    EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, attributes);
    if (context == EGL_NO_CONTEXT) {
        char code[16];
        std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(eglGetError()));
        eglTerminate(display);
        throw GlError(std::string("cannot create an OpenGL 4.5 core context (EGL error ") + code + ")");
    }
    context_ = context;
    makeCurrent();
    if (epoxy_gl_version() < 45) {
        eglDestroyContext(display, context);
        eglTerminate(display);
        throw GlError("OpenGL 4.5 is required, the context offers " + std::to_string(epoxy_gl_version() / 10) + "." + std::to_string(epoxy_gl_version() % 10));
    }
    renderer_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    version_ = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    software_ = renderer_.find("llvmpipe") != std::string::npos || renderer_.find("softpipe") != std::string::npos;
    if (debug) {
        glEnable(GL_DEBUG_OUTPUT);
        glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
        glDebugMessageCallback(debugCallback, nullptr);
    }
}

EglContext::~EglContext() {
    auto display = static_cast<EGLDisplay>(display_);
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display, static_cast<EGLContext>(context_));
    eglTerminate(display);
}

void EglContext::makeCurrent() {
    if (!eglMakeCurrent(static_cast<EGLDisplay>(display_), EGL_NO_SURFACE, EGL_NO_SURFACE, static_cast<EGLContext>(context_)))
        throw GlError("eglMakeCurrent failed");
}

std::string EglContext::describeDevices() {
    std::string out;
    const std::vector<EGLDeviceEXT> devices = queryDevices();
    auto queryString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    for (std::size_t i = 0; i < devices.size(); ++i) {
        const char* drm = queryString ? queryString(devices[i], EGL_DRM_DEVICE_FILE_EXT) : nullptr;
        out += std::to_string(i) + ": " + (isSoftwareDevice(devices[i]) ? "software" : "hardware") + (drm ? std::string(" ") + drm : std::string()) + "\n";
    }
    if (devices.empty()) out = "no EGL devices (the surfaceless platform will be used)\n";
    return out;
}

} // namespace glyphcast::gl