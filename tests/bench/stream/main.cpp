// tessera-bench-stream: one continuous session on a real server (local
// agents, VTK on EGL by default, loopback), its render rate unwatched (as
// fast as its workers go), with one WebSocket viewer and then with many,
// each acknowledging every frame as the page does, while an API client
// calls the server a few times a second and the server's memory is sampled
// every second. The bound: many viewers cost the render rate no more than
// 5 % against one, in the same run. With --compare-watch: one WebSocket
// viewer and one gRPC WatchFrames client of the same session and format in
// turn, each taking frames as fast as they come, and what a frame costs
// over each.
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "api_calls.hpp"
#include "frame_watcher.hpp"
#include "server_process.hpp"
#include "tessera/server/http_client.hpp"
#include "viewer_crowd.hpp"

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

// The bound on the render rate with many viewers against one.
constexpr double rate_bound = 0.95;
const std::string token = "bench-stream-admin";

struct Options {
    fs::path server_bin;
    std::string config = "2D-2";
    std::string scene = "sphere";
    int width = 640, height = 480;
    int workers = 2;
    // A real scene's frames: the synthetic backend's noise compresses to
    // ten times the bytes of a rendered image.
    std::string backend = "egl";
    int viewers = 50;
    // From a frame's arrival to its ack: the page acknowledges at the
    // display refresh after drawing it, one 60 Hz refresh.
    int draw_ms = 16;
    double seconds = 30;
    double warmup = 2;
    int api_period_ms = 250;
    bool json = false;
    bool quick = false;
    bool compare_watch = false;
    int rounds = 3;
    std::string log_level = "warn";
};

fs::path self_folder() {
    std::error_code error;
    const auto self = fs::read_symlink("/proc/self/exe", error);
    if (error) throw std::runtime_error("cannot read /proc/self/exe: " + error.message());
    return self.parent_path();
}

// The server's RSS sampled every second on a thread of its own.
class RssSampler {
public:
    explicit RssSampler(const tessera::bench::ServerProcess& server)
        : server_(server), thread_([this] { run(); }) {}
    ~RssSampler() {
        stopping_ = true;
        thread_.join();
    }
    std::size_t peak() const { return peak_; }

private:
    void run() {
        while (!stopping_) {
            peak_ = std::max(peak_.load(), server_.rss_bytes());
            for (int i = 0; i < 50 && !stopping_; ++i) {
                std::this_thread::sleep_for(milliseconds(20));
            }
        }
    }
    const tessera::bench::ServerProcess& server_;
    std::atomic<bool> stopping_{false};
    std::atomic<std::size_t> peak_{0};
    std::thread thread_;
};

struct Phase {
    int viewers = 0;
    double seconds = 0;
    double render_fps = 0;
    std::vector<std::uint64_t> viewer_frames;  // in the window
    double megabytes_per_second = 0;           // to all viewers together
    std::vector<double> api_ms;
    std::vector<std::string> failures;  // of viewers and API calls
};

// An API client of its own connection: one kept idle for longer than the
// server's read timeout (30 s) is closed by the server.
std::unique_ptr<tessera::server::HttpClient> connect(unsigned short port) {
    auto client = std::make_unique<tessera::server::HttpClient>("127.0.0.1", port);
    client->set_bearer(token);
    return client;
}

std::uint64_t frames_done(unsigned short port, const std::string& id) {
    const auto got = connect(port)->send("GET", "/v1/sessions/" + id);
    if (got.status != 200) {
        throw std::runtime_error(
            fmt::format("GET /v1/sessions/{}: {} {}", id, got.status, got.body.substr(0, 200)));
    }
    const auto info = nlohmann::json::parse(got.body);
    const std::string state = info.value("state", "");
    if (state == "failed" || state == "closed") {
        throw std::runtime_error("session " + id + " " + state + ": " + info.value("error", ""));
    }
    // A uint64 in protobuf's JSON: a string, left out while 0.
    return std::stoull(info.value("frames_done", "0"));
}

Phase measure(const Options& o, tessera::bench::ServerProcess& server,
              tessera::bench::ApiCalls& calls, const std::string& id, int viewers) {
    Phase phase;
    phase.viewers = viewers;
    tessera::bench::ViewerCrowd crowd(server.port(),
                                      "/v1/sessions/" + id + "/ws?access_token=" + token, viewers,
                                      milliseconds(o.draw_ms));
    if (viewers > 0) crowd.wait_for_frames(milliseconds(30000));
    std::this_thread::sleep_for(std::chrono::duration<double>(o.warmup));
    server.check_alive();
    (void)calls.take();
    const auto from_frames = crowd.frames();
    const auto from_bytes = crowd.bytes();
    const auto from_done = frames_done(server.port(), id);
    const auto start = Clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.seconds));
    const auto to_done = frames_done(server.port(), id);
    const auto end = Clock::now();
    const auto to_frames = crowd.frames();
    const auto to_bytes = crowd.bytes();
    auto taken = calls.take();
    server.check_alive();
    phase.seconds = std::chrono::duration<double>(end - start).count();
    phase.render_fps = double(to_done - from_done) / phase.seconds;
    phase.megabytes_per_second = double(to_bytes - from_bytes) / 1e6 / phase.seconds;
    for (std::size_t i = 0; i < to_frames.size(); ++i) {
        phase.viewer_frames.push_back(to_frames[i] - from_frames[i]);
    }
    phase.api_ms = std::move(taken.milliseconds);
    phase.failures = crowd.errors();
    phase.failures.insert(phase.failures.end(), taken.failures.begin(), taken.failures.end());
    return phase;
}

double mib(std::size_t bytes) { return double(bytes) / (1024.0 * 1024.0); }

tessera::bench::ServerOptions server_options(const Options& o) {
    const fs::path logs =
        fs::temp_directory_path() / ("tessera-bench-stream-" + std::to_string(getpid()));
    fs::remove_all(logs);
    fs::create_directories(logs);
    tessera::bench::ServerOptions spec;
    spec.executable = o.server_bin;
    spec.workers = o.workers;
    spec.backend = o.backend;
    spec.admin_token = token;
    spec.log_folder = logs;
    spec.log_level = o.log_level;
    return spec;
}

// The continuous session of the options, once it rendered a few frames.
std::string start_session(const Options& o, tessera::bench::ServerProcess& server) {
    const auto created = connect(server.port())
                             ->send("POST", "/v1/sessions",
                                    Json{{"config", o.config},
                                         {"scene", o.scene},
                                         {"width", o.width},
                                         {"height", o.height},
                                         {"continuous", true}}
                                        .dump());
    if (created.status != 201) {
        throw std::runtime_error(
            fmt::format("POST /v1/sessions: {} {}", created.status, created.body.substr(0, 400)));
    }
    const std::string id = nlohmann::json::parse(created.body).at("id");
    const auto deadline = Clock::now() + milliseconds(120000);
    while (frames_done(server.port(), id) < 5) {
        server.check_alive();
        if (Clock::now() >= deadline) throw std::runtime_error("session " + id + ": no frames");
        std::this_thread::sleep_for(milliseconds(100));
    }
    return id;
}

// One client's turn: frames taken, their bytes, the server's CPU meanwhile.
struct Turn {
    double seconds = 0;
    std::uint64_t frames = 0, bytes = 0;
    double server_cpu_seconds = 0;
    double ms_per_frame() const { return frames ? 1000 * seconds / double(frames) : 0; }
    double cpu_ms_per_frame() const {
        return frames ? 1000 * server_cpu_seconds / double(frames) : 0;
    }
};

template <typename Client>
Turn take_turn(const Options& o, tessera::bench::ServerProcess& server, const Client& client,
               const std::function<std::uint64_t()>& frames,
               const std::function<std::uint64_t()>& bytes) {
    client.wait_for_frames(milliseconds(30000));
    std::this_thread::sleep_for(std::chrono::duration<double>(o.warmup));
    server.check_alive();
    const auto from_frames = frames(), from_bytes = bytes();
    const double from_cpu = server.server_cpu_seconds();
    const auto start = Clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.seconds));
    Turn turn;
    turn.frames = frames() - from_frames;
    turn.bytes = bytes() - from_bytes;
    turn.server_cpu_seconds = server.server_cpu_seconds() - from_cpu;
    turn.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    server.check_alive();
    return turn;
}

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    return values.empty() ? 0 : values[values.size() / 2];
}

// One WebSocket viewer, acknowledging each frame at once, then one
// WatchFrames client, `rounds` times, both JPEG 90 at full size.
int compare_watch(const Options& o) {
    tessera::bench::ServerProcess server(server_options(o), milliseconds(120000));
    const std::string id = start_session(o, server);
    const std::string ws_target =
        "/v1/sessions/" + id + "/ws?access_token=" + token + "&still=jpeg:90&interactive=jpeg:90";
    std::vector<double> ws_ms, grpc_ms, ws_cpu, grpc_cpu;
    std::vector<std::string> failures;
    fmt::print("session {} {} {}x{}, {} {} workers, JPEG 90, {:.1f} s per turn\n", o.config,
               o.scene, o.width, o.height, o.workers, o.backend, o.seconds);
    fmt::print("{:>5} {:>9} {:>10} {:>13} {:>9}\n", "round", "client", "ms/frame", "server CPU ms",
               "KB/frame");
    for (int round = 1; round <= o.rounds; ++round) {
        for (const bool grpc : {false, true}) {
            Turn turn;
            if (grpc) {
                const tessera::bench::FrameWatcher watcher(server.grpc_address(), token, id, "jpeg",
                                                           90);
                turn = take_turn(
                    o, server, watcher, [&] { return watcher.frames(); },
                    [&] { return watcher.bytes(); });
                if (!watcher.error().empty()) failures.push_back(watcher.error());
            } else {
                const tessera::bench::ViewerCrowd viewer(server.port(), ws_target, 1,
                                                         milliseconds(0));
                turn = take_turn(
                    o, server, viewer, [&] { return viewer.frames().front(); },
                    [&] { return viewer.bytes(); });
                for (const auto& error : viewer.errors()) failures.push_back(error);
            }
            (grpc ? grpc_ms : ws_ms).push_back(turn.ms_per_frame());
            (grpc ? grpc_cpu : ws_cpu).push_back(turn.cpu_ms_per_frame());
            const char* name = grpc ? "grpc" : "websocket";
            fmt::print("{:>5} {:>9} {:>10.3f} {:>13.3f} {:>9.1f}\n", round, name,
                       turn.ms_per_frame(), turn.cpu_ms_per_frame(),
                       turn.frames ? double(turn.bytes) / 1e3 / double(turn.frames) : 0);
            if (o.json) {
                std::cout << Json{{"bench", "watch"},
                                  {"client", name},
                                  {"round", round},
                                  {"width", o.width},
                                  {"height", o.height},
                                  {"seconds", turn.seconds},
                                  {"frames", turn.frames},
                                  {"bytes", turn.bytes},
                                  {"ms_per_frame", turn.ms_per_frame()},
                                  {"server_cpu_ms_per_frame", turn.cpu_ms_per_frame()}}
                                 .dump()
                          << "\n";
            }
        }
    }
    (void)connect(server.port())->send("DELETE", "/v1/sessions/" + id);
    const double ratio = median(ws_ms) > 0 ? median(grpc_ms) / median(ws_ms) : 0;
    const double cpu_ratio = median(ws_cpu) > 0 ? median(grpc_cpu) / median(ws_cpu) : 0;
    fmt::print(
        "medians: websocket {:.3f} ms/frame ({:.3f} server CPU ms), grpc {:.3f} "
        "({:.3f}); grpc/websocket {:.3f} ms, {:.3f} CPU\n",
        median(ws_ms), median(ws_cpu), median(grpc_ms), median(grpc_cpu), ratio, cpu_ratio);
    if (o.json) {
        std::cout << Json{{"bench", "watch"},
                          {"ratio", ratio},
                          {"cpu_ratio", cpu_ratio},
                          {"failures", failures.size()}}
                         .dump()
                  << "\n";
    }
    for (const auto& failure : failures) fmt::print("failed: {}\n", failure);
    return failures.empty() ? 0 : 1;
}

int run(const Options& o) {
    tessera::bench::ServerProcess server(server_options(o), milliseconds(120000));
    const std::string id = start_session(o, server);
    std::this_thread::sleep_for(std::chrono::duration<double>(o.warmup));
    const std::size_t rss_start = server.rss_bytes();
    RssSampler rss(server);
    tessera::bench::ApiCalls calls(server.port(), token, id, milliseconds(o.api_period_ms));
    const Phase none = measure(o, server, calls, id, 0);
    const Phase one = measure(o, server, calls, id, 1);
    const Phase many = measure(o, server, calls, id, o.viewers);
    // Once the viewers left: what they held should be given back.
    std::this_thread::sleep_for(milliseconds(1000));
    const std::size_t rss_end = server.rss_bytes();
    const std::size_t rss_peak = std::max({rss.peak(), rss_start, rss_end});
    (void)connect(server.port())->send("DELETE", "/v1/sessions/" + id);

    const double ratio = one.render_fps > 0 ? many.render_fps / one.render_fps : 0;
    auto frames = many.viewer_frames;
    std::sort(frames.begin(), frames.end());
    const auto min_frames = frames.empty() ? 0 : frames.front();
    const auto median_frames = frames.empty() ? 0 : frames[frames.size() / 2];
    const auto max_frames = frames.empty() ? 0 : frames.back();
    using tessera::bench::percentile;
    fmt::print("session {} {} {}x{}, {} {} workers, {:.1f} s per phase, viewers draw {} ms\n",
               o.config, o.scene, o.width, o.height, o.workers, o.backend, o.seconds, o.draw_ms);
    fmt::print("render rate, no viewer:  {:8.2f} frames/s\n", none.render_fps);
    fmt::print("render rate, 1 viewer:   {:8.2f} frames/s\n", one.render_fps);
    fmt::print("render rate, {} viewers: {:8.2f} frames/s\n", o.viewers, many.render_fps);
    fmt::print("sent to the viewers: 1 viewer {:.1f} MB/s, {} viewers {:.1f} MB/s\n",
               one.megabytes_per_second, o.viewers, many.megabytes_per_second);
    fmt::print("ratio {} viewers / 1:    {:8.3f} (bound >= {:.2f}: {})\n", o.viewers, ratio,
               rate_bound, ratio >= rate_bound ? "within" : "BELOW");
    fmt::print("frames per viewer ({} viewers, {:.1f} s): min {} median {} max {}\n", o.viewers,
               many.seconds, min_frames, median_frames, max_frames);
    for (const Phase* phase : {&none, &one, &many}) {
        fmt::print(
            "API latency, {} viewer(s), {} calls: p50 {:.2f} ms p99 {:.2f} ms max {:.2f} ms\n",
            phase->viewers, phase->api_ms.size(), percentile(phase->api_ms, 0.5),
            percentile(phase->api_ms, 0.99), percentile(phase->api_ms, 1.0));
    }
    fmt::print("server RSS: start {:.1f} MiB, peak {:.1f} MiB, end {:.1f} MiB\n", mib(rss_start),
               mib(rss_peak), mib(rss_end));
    std::vector<std::string> failures = none.failures;
    failures.insert(failures.end(), one.failures.begin(), one.failures.end());
    failures.insert(failures.end(), many.failures.begin(), many.failures.end());
    for (const auto& failure : failures) fmt::print("failed: {}\n", failure);
    if (o.json) {
        for (const Phase* phase : {&none, &one, &many}) {
            auto sorted = phase->viewer_frames;
            std::sort(sorted.begin(), sorted.end());
            Json line{{"bench", "stream"},
                      {"config", o.config},
                      {"scene", o.scene},
                      {"width", o.width},
                      {"height", o.height},
                      {"viewers", phase->viewers},
                      {"draw_ms", o.draw_ms},
                      {"seconds", phase->seconds},
                      {"render_fps", phase->render_fps},
                      {"viewers_mb_per_s", phase->megabytes_per_second},
                      {"api_calls", phase->api_ms.size()},
                      {"api_p50_ms", percentile(phase->api_ms, 0.5)},
                      {"api_p99_ms", percentile(phase->api_ms, 0.99)},
                      {"api_max_ms", percentile(phase->api_ms, 1.0)}};
            if (!sorted.empty()) {
                line["viewer_frames_min"] = sorted.front();
                line["viewer_frames_median"] = sorted[sorted.size() / 2];
                line["viewer_frames_max"] = sorted.back();
            }
            std::cout << line.dump() << "\n";
        }
        std::cout << Json{{"bench", "stream"},
                          {"ratio", ratio},
                          {"bound", rate_bound},
                          {"rss_start_mib", mib(rss_start)},
                          {"rss_peak_mib", mib(rss_peak)},
                          {"rss_end_mib", mib(rss_end)},
                          {"failures", failures.size()}}
                         .dump()
                  << "\n";
    }
    // A viewer without frames in the window or a failed call is a broken
    // stream or API, not a slow one.
    const bool starved = std::any_of(many.viewer_frames.begin(), many.viewer_frames.end(),
                                     [](std::uint64_t n) { return n == 0; }) ||
                         one.viewer_frames.front() == 0;
    return failures.empty() && !starved ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    CLI::App app{"tessera-bench-stream: a session's render rate with one and with many viewers"};
    app.add_option("--server-bin", o.server_bin, "tessera-server (default: beside this program)");
    app.add_option("--config", o.config, "the session's sample config")->capture_default_str();
    app.add_option("--scene", o.scene, "the session's sample scene")->capture_default_str();
    app.add_option("--width", o.width, "window width")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--height", o.height, "window height")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--workers", o.workers, "local agents, one pipe each")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--backend", o.backend, "the agents' render backend: synthetic, egl, osmesa")
        ->capture_default_str();
    app.add_option("--viewers", o.viewers, "viewers of the second phase")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--draw-ms", o.draw_ms,
                   "milliseconds from a frame's arrival to its ack (16: the page on a 60 Hz "
                   "display, which acks at the refresh after drawing); 0: at once")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--seconds", o.seconds, "each phase's measurement window")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--warmup", o.warmup, "seconds before each window")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--api-period-ms", o.api_period_ms, "one API call every this often")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_flag("--json", o.json, "JSON lines after the table");
    app.add_flag("--quick", o.quick, "a few seconds and 5 viewers: proves it runs");
    app.add_flag("--compare-watch", o.compare_watch,
                 "instead: one WebSocket viewer against one gRPC WatchFrames client, in turn");
    app.add_option("--rounds", o.rounds, "--compare-watch: turns of each client")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    app.add_option("--log-level", o.log_level, "the server's log level")->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    if (o.quick) {
        o.seconds = 3;
        o.warmup = 1;
        o.viewers = 5;
        o.rounds = 1;
    }
    try {
        if (o.server_bin.empty()) o.server_bin = self_folder() / "tessera-server";
        return o.compare_watch ? compare_watch(o) : run(o);
    } catch (const std::exception& e) {
        std::cerr << "tessera-bench-stream: " << e.what() << "\n";
        return 1;
    }
}
