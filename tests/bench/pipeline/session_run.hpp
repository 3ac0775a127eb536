// One continuous session on a running server, measured: opened, warmed up,
// watched for a fixed time, closed. The server keeps the statistics of only
// its last 64 frames, so the history is polled often enough to see every
// frame of the measurement window.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace tessera::bench {

// What frames are drawn at while the camera moves (the API's
// InteractiveQuality).
struct InteractiveSpec {
    double resolution_scale = 0.5;
    double lod = 0.1;
    double sample_distance_scale = 2;
    unsigned still_after_ms = 300;
};

struct SessionSpec {
    std::filesystem::path config;  // .eqc
    std::filesystem::path scene;   // .json
    std::string camera;            // a preset of the scene; empty: its first
    int width = 1280;
    int height = 1024;
    std::string color_codec = "lz4";
    std::string depth_codec = "raw";
    std::optional<std::uint32_t> latency;  // unset: the config's
    // Every frame a new camera, so that no draw is skipped as unchanged.
    double orbit_degrees_per_frame = 1;
    std::optional<InteractiveSpec> interactive;  // unset: every frame at full quality
};

struct RunTiming {
    std::chrono::duration<double> warmup{1.0};   // after the first frame
    std::chrono::duration<double> measure{3.0};  // the measurement window
    std::uint64_t min_frames = 0;                // the window lasts until that many frames too
    std::chrono::milliseconds poll{200};
    std::chrono::milliseconds start_timeout{120000};  // scene loading, GL contexts
    std::chrono::milliseconds stall_timeout{30000};   // no frame finished for this long
};

// One finished frame as the server summarized it.
struct FrameRecord {
    std::uint64_t frame = 0;
    double seconds = 0;                    // issue to last report
    std::map<std::string, double> stages;  // seconds, the busiest channel's
    std::uint64_t bytes = 0;
    std::map<std::string, double> channel_draw;  // seconds per channel
    std::map<std::string, std::string> splits;
};

struct SessionResult {
    double fps = 0;                   // frames finished in the window over its length
    std::uint64_t window_frames = 0;  // frames finished in the window
    double window_seconds = 0;
    // Frames of the window whose statistics were seen, and their means.
    std::size_t sampled = 0;
    std::map<std::string, double> stages_ms;
    double frame_ms = 0;  // issue to last report
    // CPU milliseconds per frame of the window (0 without a probe).
    double server_cpu_ms = 0;
    double agents_cpu_ms = 0;
    double bytes_per_frame = 0;
    // Every frame seen, from the first, by frame number.
    std::map<std::uint64_t, FrameRecord> frames;
};

// The server's HTTP API on loopback, and the bearer token to send.
struct Api {
    unsigned short port = 0;
    std::string token;
};

// CPU seconds used so far by the server process and by its agents (every
// render client thread included).
struct CpuTimes {
    double server = 0;
    double agents = 0;
};
using CpuProbe = std::function<CpuTimes()>;

// Throws std::runtime_error naming the config when the server refuses the
// session, when it fails, does not start or stalls within the timeouts.
// The session is closed in every case.
// With `cpu`, the CPU time of the window is measured too.
SessionResult run_session(const Api& api, const SessionSpec& spec, const RunTiming& timing,
                          const CpuProbe& cpu = {});

// What the still after a rest costs, from the viewer's side.
struct StillResult {
    double still_ms = 0;         // from the last move's answer to its still, served as JPEG
    double moving_frame_ms = 0;  // from a move's answer to its frame served, the mean
    std::uint64_t still_frame = 0;
};

// An on-demand session of `spec` (its orbit used as the degrees of each
// move) whose camera moves `moves` times, each move's frame awaited as a
// viewer awaits it; then the still that follows the last move by itself.
// Throws as run_session does, and when the frame after the rest was drawn
// at the interactive quality.
StillResult measure_still(const Api& api, const SessionSpec& spec, int moves,
                          const RunTiming& timing);

// Waits until no pipe of the server is held by a session; throws
// std::runtime_error when some still are after `timeout`.
void wait_for_free_pipes(const Api& api, std::chrono::milliseconds timeout);

}  // namespace tessera::bench
