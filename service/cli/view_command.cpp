#include "view_command.hpp"

#define GLFW_INCLUDE_NONE
#include <GL/gl.h>
#include <GLFW/glfw3.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <deque>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <vector>

#include "view_camera.hpp"
#include "view_letterbox.hpp"
#include "view_stream.hpp"

namespace tessera::cli {
namespace {

using Clock = std::chrono::steady_clock;

// At most this many camera messages a second: as many as a display shows
// frames, however many events the mouse sends.
constexpr auto camera_interval = std::chrono::microseconds(1000000 / 60);
// The bars beside a letterboxed image: dark, as most viewers' are.
constexpr float bar_gray = 0.12f;

// glfwInit and glfwTerminate: once per view.
class Glfw {
public:
    Glfw() {
        if (glfwInit() == GLFW_TRUE) return;
        const char* description = nullptr;
        glfwGetError(&description);
        const char* display = std::getenv("DISPLAY");
        throw std::runtime_error(
            std::string("view: no display to open a window on (DISPLAY ") +
            (display ? "is \"" + std::string(display) + "\"" : std::string("is not set")) +
            "): " + (description ? description : "glfwInit failed"));
    }
    ~Glfw() { glfwTerminate(); }
    Glfw(const Glfw&) = delete;
    Glfw& operator=(const Glfw&) = delete;
};

// Frames shown in the last second, as the title's rate.
class FrameRate {
public:
    void shown(Clock::time_point now) {
        times_.push_back(now);
        while (now - times_.front() > std::chrono::seconds(1)) times_.pop_front();
    }
    double per_second() const {
        if (times_.size() < 2) return 0;
        const std::chrono::duration<double> span = times_.back() - times_.front();
        return span.count() > 0 ? double(times_.size() - 1) / span.count() : 0;
    }

private:
    std::deque<Clock::time_point> times_;
};

// The window's back buffer: RGB8, rows bottom-up as GL reads them.
struct BackBuffer {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgb;
};

void write_png(const std::string& path, const BackBuffer& buffer) {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) throw std::runtime_error("--screenshot: " + path + ": " + OIIO::geterror());
    const OIIO::ImageSpec spec(buffer.width, buffer.height, 3, OIIO::TypeDesc::UINT8);
    const auto stride = static_cast<OIIO::stride_t>(buffer.width) * 3;
    // Bottom-up rows: start at the last row and step backwards.
    const auto* top = buffer.rgb.data() + std::size_t(buffer.height - 1) * std::size_t(stride);
    if (!out->open(path, spec) ||
        !out->write_image(OIIO::TypeDesc::UINT8, top, OIIO::AutoStride, -stride) || !out->close()) {
        throw std::runtime_error("--screenshot: " + path + ": " + out->geterror());
    }
}

class Viewer {
public:
    Viewer(const ViewOptions& options, std::string session, std::unique_ptr<ViewStream> stream)
        : options_(options), session_(std::move(session)), stream_(std::move(stream)) {}

    // The exit code.
    int run(std::ostream& err) {
        stream_->start([] { glfwPostEmptyEvent(); });
        if (const auto quality = quality_message(options_.interactive, options_.still);
            !quality.empty()) {
            stream_->send(quality);
        }
        spdlog::info("{}: waiting for the first frame", session_);
        for (;;) {
            const auto wait = pending_.empty()
                                  ? std::chrono::duration<double>(0.5)
                                  : std::chrono::duration<double>(next_camera_ - Clock::now());
            if (wait.count() > 0) {
                glfwWaitEventsTimeout(wait.count());
            } else {
                glfwPollEvents();
            }
            if (window_ && glfwWindowShouldClose(window_.get())) return finish(0);
            if (auto frame = stream_->take_frame()) {
                show(std::move(*frame));
                if (options_.frames && shown_ >= *options_.frames) return finish(0);
            } else if (damaged_) {
                present(false);
            }
            if (const auto end = stream_->end()) {
                err << "tessera: view: session " << session_ << (end->closed ? " ended: " : ": ")
                    << end->reason << "\n";
                return finish(1);
            }
            send_camera();
        }
    }

private:
    static Viewer& of(GLFWwindow* window) {
        return *static_cast<Viewer*>(glfwGetWindowUserPointer(window));
    }

    void open_window(int width, int height) {
        glfwDefaultWindowHints();
        glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
        window_.reset(glfwCreateWindow(width, height, session_.c_str(), nullptr, nullptr));
        if (!window_) {
            const char* description = nullptr;
            glfwGetError(&description);
            throw std::runtime_error(std::string("view: cannot open a window: ") +
                                     (description ? description : "glfwCreateWindow failed"));
        }
        GLFWwindow* window = window_.get();
        glfwSetWindowUserPointer(window, this);
        glfwMakeContextCurrent(window);
        glfwSwapInterval(1);
        glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
            if (key == GLFW_KEY_ESCAPE && action == GLFW_PRESS) glfwSetWindowShouldClose(w, 1);
        });
        glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
            if (button != GLFW_MOUSE_BUTTON_LEFT) return;
            Viewer& viewer = of(w);
            viewer.dragging_ = action == GLFW_PRESS;
            glfwGetCursorPos(w, &viewer.cursor_x_, &viewer.cursor_y_);
        });
        glfwSetCursorPosCallback(window,
                                 [](GLFWwindow* w, double x, double y) { of(w).drag(x, y); });
        glfwSetScrollCallback(window, [](GLFWwindow* w, double, double notches) {
            of(w).move(wheel_delta(notches));
        });
        glfwSetFramebufferSizeCallback(window,
                                       [](GLFWwindow* w, int, int) { of(w).damaged_ = true; });
        glfwSetWindowRefreshCallback(window, [](GLFWwindow* w) { of(w).damaged_ = true; });

        glGenTextures(1, &texture_);
        glBindTexture(GL_TEXTURE_2D, texture_);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
    }

    void drag(double x, double y) {
        if (!dragging_) return;
        int width = 0, height = 0;
        glfwGetWindowSize(window_.get(), &width, &height);
        // The image as large as it is on screen, so that a drag across it
        // turns the same whatever the window's shape.
        const Viewport view = letterbox(image_width_, image_height_, width, height);
        move(drag_delta(x - cursor_x_, y - cursor_y_, view.width, view.height));
        cursor_x_ = x;
        cursor_y_ = y;
    }

    void move(const CameraDelta& delta) { pending_ += delta; }

    void send_camera() {
        const auto now = Clock::now();
        if (pending_.empty() || now < next_camera_) return;
        stream_->send(camera_message(pending_));
        pending_ = {};
        next_camera_ = now + camera_interval;
    }

    // The first frame opens the window at its size; interactive frames
    // (half size) are scaled up to it like any other.
    void show(ViewFrame frame) {
        if (!window_) open_window(frame.header.width, frame.header.height);
        glBindTexture(GL_TEXTURE_2D, texture_);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, frame.image.width, frame.image.height, 0, GL_RGBA,
                     GL_UNSIGNED_BYTE, frame.image.rgba.data());
        image_width_ = frame.image.width;
        image_height_ = frame.image.height;
        present(true);
        ++shown_;
        stream_->send(ack_message(frame.header.frame));
        rate_.shown(Clock::now());
        glfwSetWindowTitle(window_.get(), fmt::format("{} · frame {} · {:.1f} FPS", session_,
                                                      frame.header.frame, rate_.per_second())
                                              .c_str());
        spdlog::info("{}: frame {} shown, {}x{} {}{}", session_, frame.header.frame,
                     frame.header.width, frame.header.height, format_name(frame.header.format),
                     frame.header.still ? " still" : "");
    }

    void present(bool fresh) {
        damaged_ = false;
        int width = 0, height = 0;
        glfwGetFramebufferSize(window_.get(), &width, &height);
        glViewport(0, 0, width, height);
        glClearColor(bar_gray, bar_gray, bar_gray, 1);
        glClear(GL_COLOR_BUFFER_BIT);
        const Viewport view = letterbox(image_width_, image_height_, width, height);
        if (view.width > 0 && view.height > 0) {
            glViewport(view.x, view.y, view.width, view.height);
            // The image's rows come top first: texture row 0 at the top.
            static constexpr GLfloat corners[] = {-1, -1, 1, -1, -1, 1, 1, 1};
            static constexpr GLfloat texels[] = {0, 1, 1, 1, 0, 0, 1, 0};
            glEnable(GL_TEXTURE_2D);
            glBindTexture(GL_TEXTURE_2D, texture_);
            glEnableClientState(GL_VERTEX_ARRAY);
            glEnableClientState(GL_TEXTURE_COORD_ARRAY);
            glVertexPointer(2, GL_FLOAT, 0, corners);
            glTexCoordPointer(2, GL_FLOAT, 0, texels);
            glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
        }
        if (fresh && !options_.screenshot.empty() && width > 0 && height > 0) {
            back_.width = width;
            back_.height = height;
            back_.rgb.resize(std::size_t(width) * std::size_t(height) * 3);
            glReadBuffer(GL_BACK);
            glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, back_.rgb.data());
        }
        glfwSwapBuffers(window_.get());
    }

    int finish(int code) {
        if (!options_.screenshot.empty()) {
            if (back_.rgb.empty()) {
                throw std::runtime_error("--screenshot: " + options_.screenshot +
                                         ": no frame was shown");
            }
            write_png(options_.screenshot, back_);
        }
        return code;
    }

    struct DestroyWindow {
        void operator()(GLFWwindow* window) const { glfwDestroyWindow(window); }
    };

    const ViewOptions& options_;
    const std::string session_;
    // Declared in this order so that the stream (whose thread wakes GLFW)
    // stops first, then the window goes, then GLFW.
    Glfw glfw_;
    std::unique_ptr<GLFWwindow, DestroyWindow> window_;
    std::unique_ptr<ViewStream> stream_;

    GLuint texture_ = 0;
    int image_width_ = 0;
    int image_height_ = 0;
    bool damaged_ = false;
    unsigned shown_ = 0;
    FrameRate rate_;
    BackBuffer back_;

    bool dragging_ = false;
    double cursor_x_ = 0;
    double cursor_y_ = 0;
    CameraDelta pending_;
    Clock::time_point next_camera_{};
};

}  // namespace

int run_view(const ViewOptions& options, std::ostream&, std::ostream& err) {
    try {
        const SessionUrl url = parse_session_url(options.url);
        if (options.api_key.empty()) {
            throw std::invalid_argument(
                "--api-key: the session's stream needs one (or $TESSERA_API_KEY)");
        }
        // Connected before the window system is asked for, so that a bad
        // URL or key is told on a machine without a display too.
        auto stream = std::make_unique<ViewStream>(url, options.api_key,
                                                   std::chrono::milliseconds(options.timeout_ms));
        Viewer viewer(options, url.session, std::move(stream));
        return viewer.run(err);
    } catch (const std::exception& e) {
        err << "tessera: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace tessera::cli
