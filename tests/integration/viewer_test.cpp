// `tessera view` as a person sees it: a real server (synthetic local
// workers), the viewer as a process in an X server of the test's own
// (Xvfb, so that no other test's window covers it), the screen read back
// from outside and compared with the session's frame; a mouse drag in the
// window (xdotool) orbits the camera and the window shows the new frame.
// The session's end ends the viewer with its reason; a wrong key, an
// unknown session and a missing display are told as such.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <thread>

#include "process.hpp"
#include "tessera/server/http_client.hpp"
#include "test_server.hpp"
// After the protobuf headers: OpenImageIO's byte-swap macros hide the
// functions protobuf's port.h calls.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
// Last: Xlib's macros (None, Status, Bool) would break the headers above.
#include <X11/Xlib.h>
#include <X11/Xutil.h>

namespace tessera::integration {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using std::chrono::milliseconds;
using tessera::server::HttpClient;
using ::testing::HasSubstr;

const std::string bin = TESSERA_BIN_DIR;
const std::string token = "viewer-test-admin";
constexpr milliseconds startup{60000};
constexpr milliseconds shown_within{30000};

// RGB8, rows top first.
struct Picture {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgb;

    const std::uint8_t* at(int x, int y) const {
        return rgb.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3;
    }
};

Picture decode_png(const std::string& bytes) {
    OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    auto in = OIIO::ImageInput::open("frame.png", nullptr, &proxy);
    if (!in) throw std::runtime_error("frame.png: " + OIIO::geterror());
    const auto& spec = in->spec();
    Picture out{spec.width, spec.height, {}};
    out.rgb.resize(std::size_t(spec.width) * std::size_t(spec.height) * 3);
    if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, out.rgb.data())) {
        throw std::runtime_error("frame.png: " + in->geterror());
    }
    return out;
}

Picture read_png(const fs::path& path) {
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) throw std::runtime_error(path.string() + ": " + OIIO::geterror());
    const auto& spec = in->spec();
    Picture out{spec.width, spec.height, {}};
    out.rgb.resize(std::size_t(spec.width) * std::size_t(spec.height) * 3);
    if (!in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, out.rgb.data())) {
        throw std::runtime_error(path.string() + ": " + in->geterror());
    }
    return out;
}

void write_png(const fs::path& path, const Picture& picture) {
    auto out = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(out && out->open(path.string(), OIIO::ImageSpec(picture.width, picture.height, 3,
                                                                OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, picture.rgb.data()) && out->close());
}

Picture crop(const Picture& from, int x, int y, int width, int height) {
    Picture out{width, height, {}};
    for (int row = 0; row < height; ++row) {
        const auto* begin = from.at(x, y + row);
        out.rgb.insert(out.rgb.end(), begin, begin + std::size_t(width) * 3);
    }
    return out;
}

// The largest difference of a channel between two pictures of one size.
int worst_difference(const Picture& a, const Picture& b) {
    if (a.width != b.width || a.height != b.height) return 256;
    int worst = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i) {
        worst = std::max(worst, std::abs(int(a.rgb[i]) - int(b.rgb[i])));
    }
    return worst;
}

double fraction_different(const Picture& a, const Picture& b) {
    std::size_t different = 0;
    for (std::size_t i = 0; i < a.rgb.size(); i += 3) {
        if (!std::equal(a.rgb.begin() + long(i), a.rgb.begin() + long(i) + 3,
                        b.rgb.begin() + long(i))) {
            ++different;
        }
    }
    return double(different) / double(a.rgb.size() / 3);
}

// A lossless still drawn at its own size is the file's pixels; linear
// filtering exactly at texel centres may still round a channel by one.
constexpr int still_tolerance = 1;

// The bars beside a letterboxed image: the viewer clears to 0.12 gray,
// 31 of 255 (or 30, as the driver rounds).
bool bar(const std::uint8_t* p) {
    return std::abs(p[0] - 31) <= 1 && std::abs(p[1] - 31) <= 1 && std::abs(p[2] - 31) <= 1;
}

// An X server of the test's own: Xvfb picks a free display and says which.
class XServer {
public:
    explicit XServer(const fs::path& folder) {
        const auto out = folder / "xvfb.out";
        process_ = std::make_unique<Process>(
            std::vector<std::string>{"/usr/bin/Xvfb", "-displayfd", "1", "-screen", "0",
                                     "800x600x24", "-nolisten", "tcp"},
            out, folder / "xvfb.err");
        const std::regex number(R"((\d+)\n)");
        std::smatch m;
        if (wait_until(
                [&] {
                    const auto text = read_text(out);
                    return std::regex_search(text, m, number);
                },
                milliseconds(20000))) {
            const auto text = read_text(out);
            std::regex_search(text, m, number);
            display_.assign(1, ':');
            display_ += m[1].str();
        }
    }
    ~XServer() {
        process_->signal(SIGTERM);
        process_->wait_for_exit(milliseconds(5000));
    }

    const std::string& display() const { return display_; }

    // The whole screen, as any screenshot tool reads it.
    Picture screenshot() const {
        Display* x = XOpenDisplay(display_.c_str());
        if (!x) throw std::runtime_error("XOpenDisplay " + display_ + " failed");
        const int screen = DefaultScreen(x);
        const int width = DisplayWidth(x, screen), height = DisplayHeight(x, screen);
        XImage* image = XGetImage(x, RootWindow(x, screen), 0, 0, unsigned(width), unsigned(height),
                                  AllPlanes, ZPixmap);
        Picture out{width, height, std::vector<std::uint8_t>(std::size_t(width * height) * 3)};
        for (int y = 0; y < height; ++y) {
            for (int x0 = 0; x0 < width; ++x0) {
                const unsigned long pixel = XGetPixel(image, x0, y);
                auto* p =
                    out.rgb.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x0)) * 3;
                p[0] = std::uint8_t((pixel & image->red_mask) >> 16);
                p[1] = std::uint8_t((pixel & image->green_mask) >> 8);
                p[2] = std::uint8_t(pixel & image->blue_mask);
            }
        }
        XDestroyImage(image);
        XCloseDisplay(x);
        return out;
    }

private:
    std::unique_ptr<Process> process_;
    std::string display_;
};

struct Geometry {
    std::string window;
    int x = 0, y = 0, width = 0, height = 0;
};

class ViewerTest : public ::testing::Test {
protected:
    void SetUp() override {
        server_ = std::make_unique<TestServer>(
            folder_, std::vector<std::string>{"--local-workers", "2", "--local-backend",
                                              "synthetic", "--admin-token", token});
        port_ = server_->port();
        ASSERT_NE(port_, 0) << server_->log();
        client_ = server_->client(token);
        ASSERT_TRUE(server_->wait_for_nodes(*client_, 2, startup)) << server_->log();
    }

    void TearDown() override {
        viewer_.reset();
        server_.reset();
    }

    // A session at rest with its first frame done, so that a viewer's
    // first message is that frame.
    std::string open() {
        const auto created =
            client_->send("POST", "/v1/sessions",
                          R"({"config":"2D-2","scene":"sphere","width":320,"height":240})");
        EXPECT_EQ(created.status, 201) << created.body;
        const std::string id = json::parse(created.body).value("id", "");
        latest_frame(id);
        return id;
    }

    std::string url(const std::string& id) const {
        return "http://127.0.0.1:" + std::to_string(port_) + "/v1/sessions/" + id;
    }

    // The session's latest frame and its number.
    std::pair<std::uint64_t, Picture> latest_frame(const std::string& id) {
        const auto frame =
            client_->send("GET", "/v1/sessions/" + id + "/frame.png?timeout_ms=20000");
        EXPECT_EQ(frame.status, 200) << frame.body;
        const auto number = server::header(frame, "Tessera-Frame");
        EXPECT_TRUE(number.has_value());
        return {number ? std::stoull(*number) : 0, decode_png(frame.body)};
    }

    std::vector<std::string> in_display(std::vector<std::string> argv) const {
        argv.insert(argv.begin(), {"/usr/bin/env", "DISPLAY=" + x_->display()});
        return argv;
    }

    void start_x() {
        x_ = std::make_unique<XServer>(folder_);
        ASSERT_FALSE(x_->display().empty()) << read_text(folder_ / "xvfb.err");
    }

    void start_viewer(std::vector<std::string> args) {
        args.insert(args.begin(), {bin + "/tessera", "--log-level", "info", "view"});
        viewer_ = std::make_unique<Process>(in_display(std::move(args)), folder_ / "viewer.out",
                                            folder_ / "viewer.err");
    }

    // The frames the viewer said it showed: number, size, format, still.
    std::vector<std::smatch> shown() const {
        static const std::regex line(R"(frame (\d+) shown, (\d+)x(\d+) (jpeg|png)( still)?)");
        log_ = read_text(folder_ / "viewer.err");
        return {std::sregex_iterator(log_.begin(), log_.end(), line), std::sregex_iterator()};
    }

    // The newest still PNG the viewer showed; nothing before one.
    std::optional<std::uint64_t> last_png_still() const {
        std::optional<std::uint64_t> out;
        for (const auto& m : shown()) {
            if (m[4] == "png" && m[5].matched) out = std::stoull(m[1].str());
        }
        return out;
    }

    // xdotool in the test's display; its standard output.
    std::string xdotool(std::vector<std::string> args) {
        args.insert(args.begin(), "xdotool");
        const auto out = folder_ / "xdotool.out";
        Process tool(in_display(std::move(args)), out, folder_ / "xdotool.err");
        const auto status = tool.wait_for_exit(milliseconds(15000));
        EXPECT_TRUE(status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0)
            << read_text(folder_ / "xdotool.err");
        return read_text(out);
    }

    Geometry window_of(const std::string& session) {
        const std::string text = xdotool(
            {"search", "--sync", "--name", "^" + session + " ", "getwindowgeometry", "--shell"});
        Geometry out;
        const auto field = [&](const std::string& key) {
            std::smatch m;
            const std::regex line(key + R"(=(\d+))");
            return std::regex_search(text, m, line) ? std::stoi(m[1].str()) : -1;
        };
        std::smatch m;
        if (std::regex_search(text, m, std::regex(R"(WINDOW=(\d+))"))) out.window = m[1].str();
        out.x = field("\nX");
        out.y = field("\nY");
        out.width = field("WIDTH");
        out.height = field("HEIGHT");
        return out;
    }

    // The window's part of the screen once it shows `expected` (the screen
    // takes the swap a moment after the viewer logged it), else the last
    // one seen.
    Picture screen_showing(const Geometry& window, const Picture& expected,
                           const std::string& name) {
        Picture last;
        Picture screen;
        wait_until(
            [&] {
                screen = x_->screenshot();
                last = crop(screen, window.x, window.y, window.width, window.height);
                return worst_difference(last, expected) <= still_tolerance;
            },
            milliseconds(5000));
        write_png(folder_ / (name + ".png"), screen);
        return last;
    }

    fs::path folder_ = test_folder();
    std::unique_ptr<TestServer> server_;
    std::unique_ptr<HttpClient> client_;
    unsigned short port_ = 0;
    std::unique_ptr<XServer> x_;
    std::unique_ptr<Process> viewer_;
    mutable std::string log_;
};

TEST_F(ViewerTest, ShowsTheSessionsFrameAndADragOrbitsTheCamera) {
    const std::string id = open();
    ASSERT_NO_FATAL_FAILURE(start_x());
    const fs::path back = folder_ / "back-buffer.png";
    start_viewer({url(id), "--api-key", token, "--still", "png", "--screenshot", back.string()});
    ASSERT_TRUE(wait_until([&] { return last_png_still().has_value(); }, shown_within))
        << read_text(folder_ / "viewer.err");
    const std::uint64_t first = *last_png_still();
    auto [number, frame] = latest_frame(id);
    // At rest nothing new is rendered: the latest frame is the one shown.
    EXPECT_EQ(number, first);

    const Geometry window = window_of(id);
    ASSERT_EQ(window.width, 320);
    ASSERT_EQ(window.height, 240);
    const Picture before = screen_showing(window, frame, "screen-before");
    EXPECT_LE(worst_difference(before, frame), still_tolerance)
        << "the window does not show frame " << first << "; see " << folder_;

    const auto frames_done = [&] {
        const auto session = client_->send("GET", "/v1/sessions/" + id);
        // uint64 in protobuf's JSON: a string.
        return std::stoull(json::parse(session.body).value("frames_done", std::string("0")));
    };
    const std::uint64_t done_before = frames_done();

    // A left drag across a third of the window, a step every 50 ms: closer
    // together than the server's rest time, so the camera moves for a
    // second and interactive frames come whatever the machine's load.
    std::vector<std::string> drag{"mousemove", "--window", window.window, "60", "120",
                                  "mousedown", "1"};
    for (int step = 1; step <= 20; ++step) {
        drag.insert(drag.end(), {"sleep", "0.05", "mousemove", "--window", window.window,
                                 std::to_string(60 + 5 * step), "120"});
    }
    drag.insert(drag.end(), {"mouseup", "1"});
    xdotool(drag);

    // At rest again: the newest frame as a still, the one the server has.
    std::uint64_t moved = 0;
    Picture after_frame;
    ASSERT_TRUE(wait_until(
        [&] {
            const auto still = last_png_still();
            if (!still || *still <= first) return false;
            auto [latest, picture] = latest_frame(id);
            moved = latest;
            after_frame = std::move(picture);
            return *still == latest;
        },
        shown_within))
        << read_text(folder_ / "viewer.err");
    EXPECT_GT(frames_done(), done_before);
    bool interactive = false;
    for (const auto& m : shown()) interactive |= m[4] == "jpeg" && m[2] == "160" && !m[5].matched;
    EXPECT_TRUE(interactive) << "no half-size JPEG frame shown while dragging:\n" << log_;

    // The camera moved: another picture, and the window shows it.
    EXPECT_GT(fraction_different(after_frame, frame), 0.5);
    const Picture after = screen_showing(window, after_frame, "screen-after");
    EXPECT_LE(worst_difference(after, after_frame), still_tolerance)
        << "the window does not show frame " << moved << "; see " << folder_;
    EXPECT_GT(fraction_different(after, before), 0.5);

    // A wider window: the image as high as the window, so at its own size
    // again, centred between bars of 160 pixels.
    xdotool({"windowsize", window.window, "640", "240"});
    Picture wide;
    const bool letterboxed = wait_until(
        [&] {
            wide = x_->screenshot();
            for (int y = 0; y < 240; ++y) {
                for (int x : {0, 159, 480, 639}) {
                    if (!bar(wide.at(x, y))) return false;
                }
            }
            return worst_difference(crop(wide, 160, 0, 320, 240), after_frame) <= still_tolerance;
        },
        milliseconds(5000));
    write_png(folder_ / "screen-wide.png", wide);
    EXPECT_TRUE(letterboxed) << "not the frame between bars; see " << folder_;

    // Escape ends it, with the back buffer of the last frame as its screenshot.
    // The press alone: the window is gone before a release could reach it.
    xdotool({"keydown", "--window", window.window, "Escape"});
    const auto status = viewer_->wait_for_exit(milliseconds(10000));
    ASSERT_TRUE(status.has_value()) << "Escape did not end the viewer";
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0)
        << read_text(folder_ / "viewer.err");
    EXPECT_LE(worst_difference(read_png(back), after_frame), still_tolerance);
}

TEST_F(ViewerTest, EndsAfterTheFramesAskedForWithItsBackBufferAsScreenshot) {
    const std::string id = open();
    ASSERT_NO_FATAL_FAILURE(start_x());
    const fs::path back = folder_ / "back-buffer.png";
    // The frame as a JPEG still at once, then again as PNG once asked.
    start_viewer({url(id), "--api-key", token, "--still", "png", "--frames", "2", "--screenshot",
                  back.string()});
    const auto status = viewer_->wait_for_exit(shown_within);
    ASSERT_TRUE(status.has_value()) << read_text(folder_ / "viewer.err");
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0)
        << read_text(folder_ / "viewer.err");
    const auto frames = shown();
    ASSERT_EQ(frames.size(), 2u) << log_;
    EXPECT_EQ(frames[0][4], "jpeg");
    EXPECT_EQ(frames[1][4], "png");
    const auto [number, frame] = latest_frame(id);
    EXPECT_EQ(std::to_string(number), frames[1][1].str());
    EXPECT_LE(worst_difference(read_png(back), frame), still_tolerance);
}

TEST_F(ViewerTest, TheSessionsEndEndsTheViewerWithTheReason) {
    const std::string id = open();
    ASSERT_NO_FATAL_FAILURE(start_x());
    start_viewer({url(id), "--api-key", token});
    ASSERT_TRUE(wait_until([&] { return !shown().empty(); }, shown_within))
        << read_text(folder_ / "viewer.err");
    EXPECT_EQ(client_->send("DELETE", "/v1/sessions/" + id).status, 200);
    const auto status = viewer_->wait_for_exit(milliseconds(15000));
    ASSERT_TRUE(status.has_value()) << "the viewer outlived its session";
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 1);
    EXPECT_THAT(read_text(folder_ / "viewer.err"),
                HasSubstr("tessera: view: session " + id + " ended: "));
}

TEST_F(ViewerTest, ALostServerEndsTheViewerSayingSo) {
    const std::string id = open();
    ASSERT_NO_FATAL_FAILURE(start_x());
    start_viewer({url(id), "--api-key", token});
    ASSERT_TRUE(wait_until([&] { return !shown().empty(); }, shown_within))
        << read_text(folder_ / "viewer.err");
    // No close handshake, no reason: the connection just goes.
    server_->kill(SIGKILL);
    const auto status = viewer_->wait_for_exit(milliseconds(15000));
    ASSERT_TRUE(status.has_value()) << "the viewer outlived its server";
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 1);
    EXPECT_THAT(read_text(folder_ / "viewer.err"),
                HasSubstr("tessera: view: session " + id + ": the stream broke: "));
}

// Told before any window is asked for, so these need no display.
TEST_F(ViewerTest, AnUnknownSessionIsToldAs404) {
    Process viewer({bin + "/tessera", "view", url("s99"), "--api-key", token},
                   folder_ / "viewer.out", folder_ / "viewer.err");
    const auto status = viewer.wait_for_exit(milliseconds(15000));
    ASSERT_TRUE(status.has_value());
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 1);
    const std::string err = read_text(folder_ / "viewer.err");
    EXPECT_THAT(err, HasSubstr(url("s99") + " answered 404"));
    EXPECT_THAT(err, HasSubstr("(no such session, or not this key's)"));
}

TEST_F(ViewerTest, AWrongKeyIsToldAs401) {
    const std::string id = open();
    Process viewer({bin + "/tessera", "view", url(id), "--api-key", "not-a-key"},
                   folder_ / "viewer.out", folder_ / "viewer.err");
    const auto status = viewer.wait_for_exit(milliseconds(15000));
    ASSERT_TRUE(status.has_value());
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 1);
    const std::string err = read_text(folder_ / "viewer.err");
    EXPECT_THAT(err, HasSubstr(url(id) + " answered 401"));
    EXPECT_THAT(err, HasSubstr("the API key was refused"));
}

TEST_F(ViewerTest, NoDisplayIsToldNamingDisplay) {
    const std::string id = open();
    Process viewer(
        {"/usr/bin/env", "-u", "DISPLAY", bin + "/tessera", "view", url(id), "--api-key", token},
        folder_ / "viewer.out", folder_ / "viewer.err");
    const auto status = viewer.wait_for_exit(milliseconds(15000));
    ASSERT_TRUE(status.has_value());
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 1);
    EXPECT_THAT(read_text(folder_ / "viewer.err"),
                HasSubstr("view: no display to open a window on (DISPLAY is not set)"));
}

}  // namespace
}  // namespace tessera::integration
