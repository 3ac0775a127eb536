// An on-screen GLFW window: a destination channel a person looks at, as a
// display-wall or CAVE screen would be.
#include <GLFW/glfw3.h>

#include <mutex>
#include <stdexcept>
#include <string>

#include "backends.hpp"

namespace tessera::render {
namespace {

// glfwInit once per process; glfwTerminate would destroy every window, so
// it is left to process exit.
void initialize_glfw() {
    static bool ok = false;
    static std::once_flag once;
    std::call_once(once, [] { ok = glfwInit() == GLFW_TRUE; });
    if (!ok) {
        const char* description = nullptr;
        glfwGetError(&description);
        throw std::runtime_error(std::string("glfw backend: glfwInit failed (is DISPLAY set?): ") +
                                 (description ? description : "no description"));
    }
}

// GLFW's window calls are not thread-safe; pipes create theirs one by one.
std::mutex& glfw_mutex() {
    static std::mutex m;
    return m;
}

class GlfwContext final : public Context {
public:
    GlfwContext(int width, int height, const std::string& title) : Context(width, height) {
        initialize_glfw();
        std::lock_guard lock(glfw_mutex());
        glfwDefaultWindowHints();
        glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
        glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 2);
        glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
        glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
        glfwWindowHint(GLFW_SAMPLES, 0);
        glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
        window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
        if (!window_) {
            const char* description = nullptr;
            glfwGetError(&description);
            throw std::runtime_error(std::string("glfw backend: glfwCreateWindow failed: ") +
                                     (description ? description : "no description"));
        }
    }
    ~GlfwContext() override {
        if (is_current()) release();
        std::lock_guard lock(glfw_mutex());
        glfwDestroyWindow(window_);
    }

    void make_current() override { glfwMakeContextCurrent(window_); }
    void release() override { glfwMakeContextCurrent(nullptr); }
    bool is_current() const override { return glfwGetCurrentContext() == window_; }
    void present() override {
        glfwSwapBuffers(window_);
        glfwPollEvents();
    }
    Backend backend() const override { return Backend::glfw; }

private:
    GLFWwindow* window_ = nullptr;
};

}  // namespace

std::unique_ptr<Context> create_glfw_context(int width, int height, const std::string& title) {
    return std::make_unique<GlfwContext>(width, height, title);
}

}  // namespace tessera::render
