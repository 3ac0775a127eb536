// EGL on Mesa's surfaceless platform: no X server, no GPU device needed.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <mutex>
#include <stdexcept>
#include <string>

#include "backends.hpp"

namespace tessera::render {
namespace {

std::string egl_error(const char* call) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", eglGetError());
    return std::string("egl backend: ") + call + " failed with EGL error " + code;
}

// One display per process, initialized once and never terminated:
// eglTerminate would pull the display from under every other pipe's context.
EGLDisplay surfaceless_display() {
    static EGLDisplay display = EGL_NO_DISPLAY;
    static std::string failure;
    static std::once_flag once;
    std::call_once(once, [] {
        auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
            eglGetProcAddress("eglGetPlatformDisplayEXT"));
        if (!get_platform_display) {
            failure = "egl backend: eglGetPlatformDisplayEXT is not available";
            return;
        }
        EGLDisplay d =
            get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        EGLint major = 0, minor = 0;
        if (d == EGL_NO_DISPLAY) {
            failure = egl_error("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)");
        } else if (!eglInitialize(d, &major, &minor)) {
            failure = egl_error("eglInitialize");
        } else {
            display = d;
        }
    });
    if (display == EGL_NO_DISPLAY) throw std::runtime_error(failure);
    return display;
}

// The bound API is per thread and starts as OpenGL ES: every thread that
// creates, binds or releases a desktop GL context must bind it first.
void bind_opengl_api() {
    if (!eglBindAPI(EGL_OPENGL_API))
        throw std::runtime_error(egl_error("eglBindAPI(EGL_OPENGL_API)"));
}

class EglContext final : public Context {
public:
    EglContext(int width, int height) : Context(width, height), display_(surfaceless_display()) {
        bind_opengl_api();
        const EGLint config_attributes[] = {EGL_SURFACE_TYPE,
                                            EGL_PBUFFER_BIT,
                                            EGL_RENDERABLE_TYPE,
                                            EGL_OPENGL_BIT,
                                            EGL_RED_SIZE,
                                            8,
                                            EGL_GREEN_SIZE,
                                            8,
                                            EGL_BLUE_SIZE,
                                            8,
                                            EGL_ALPHA_SIZE,
                                            8,
                                            EGL_DEPTH_SIZE,
                                            24,
                                            EGL_NONE};
        EGLConfig config = nullptr;
        EGLint count = 0;
        if (!eglChooseConfig(display_, config_attributes, &config, 1, &count) || count < 1) {
            throw std::runtime_error(egl_error("eglChooseConfig(RGBA8, depth 24, pbuffer)"));
        }
        // VTK 9.1 needs OpenGL 3.2 core.
        const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                             3,
                                             EGL_CONTEXT_MINOR_VERSION,
                                             2,
                                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                             EGL_NONE};
        context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attributes);
        if (context_ == EGL_NO_CONTEXT) {
            throw std::runtime_error(egl_error("eglCreateContext(OpenGL 3.2 core)"));
        }
        // VTK draws into its own framebuffer objects; a pbuffer only gives
        // framebuffer 0 a valid target for the blit VTK ends a frame with.
        const EGLint surface_attributes[] = {EGL_WIDTH, width, EGL_HEIGHT, height, EGL_NONE};
        surface_ = eglCreatePbufferSurface(display_, config, surface_attributes);
    }

    ~EglContext() override {
        if (is_current()) release();
        if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
        eglDestroyContext(display_, context_);
    }

    void make_current() override {
        bind_opengl_api();
        if (!eglMakeCurrent(display_, surface_, surface_, context_)) {
            throw std::runtime_error(egl_error("eglMakeCurrent"));
        }
    }
    void release() override {
        eglBindAPI(EGL_OPENGL_API);
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }
    bool is_current() const override { return eglGetCurrentContext() == context_; }
    void present() override {}
    Backend backend() const override { return Backend::egl; }

private:
    EGLDisplay display_;
    EGLContext context_ = EGL_NO_CONTEXT;
    EGLSurface surface_ = EGL_NO_SURFACE;
};

}  // namespace

std::unique_ptr<Context> create_egl_context(int width, int height) {
    return std::make_unique<EglContext>(width, height);
}

}  // namespace tessera::render
