// The device interface of the render worker: a GL context with a drawable
// of a window's size, made current on its pipe's thread. One implementation
// per GL backend (egl_context.cpp, osmesa_context.cpp, glfw_context.cpp); the
// renderer above sees only this. The synthetic backend has no context: its
// windows fill their buffers on the CPU (window.hpp).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace tessera::render {

enum class Backend : std::uint8_t {
    egl,     // Mesa's surfaceless EGL platform: headless, the default
    osmesa,  // off-screen Mesa, the fallback where EGL is missing
    glfw,    // an on-screen window, where a display exists
    // No GL: a deterministic pattern drawn on the CPU, so that what is
    // measured is the pipeline itself (readback, transfer, compositing).
    synthetic,
};

// "egl", "osmesa", "glfw" or "synthetic"; throws std::invalid_argument
// naming the choices.
Backend parse_backend(std::string_view name);
std::string_view to_string(Backend backend);

class Context {
public:
    virtual ~Context() = default;
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;

    // Binds the context to the calling thread; throws std::runtime_error.
    virtual void make_current() = 0;
    // Leaves the calling thread with no current context.
    virtual void release() = 0;
    virtual bool is_current() const = 0;
    // Shows what was drawn (on-screen windows); no-op off-screen.
    virtual void present() = 0;
    virtual Backend backend() const = 0;

    int width() const { return width_; }
    int height() const { return height_; }

protected:
    Context(int width, int height) : width_(width), height_(height) {}

private:
    int width_;
    int height_;
};

// Creates a context of the given backend, not current on any thread.
// Throws std::runtime_error saying which call of which backend failed, and
// std::invalid_argument for the synthetic backend, which has none.
std::unique_ptr<Context> create_context(Backend backend, int width, int height,
                                        const std::string& title);

}  // namespace tessera::render
