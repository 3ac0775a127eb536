// tessera-bench-pipeline's command line: which benches and cases, for how
// long, against which server.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace tessera::bench {

namespace fs = std::filesystem;

struct Options {
    fs::path server_bin;
    fs::path configs;
    fs::path scene;
    fs::path lb_scene;
    std::string lb_camera = "corner";
    std::string window = "1280x1024";
    int width = 1280, height = 1024;
    std::vector<std::string> codecs{"raw", "rle", "lz4", "zstd:1", "jpeg:90"};
    std::vector<std::string> db_codecs{"raw/raw", "lz4/raw", "lz4/depth24+lz4", "lz4/depth16+lz4"};
    std::vector<std::string> backends{"synthetic", "vtk"};
    std::vector<std::string> modes{"2D", "DB"};
    std::vector<std::string> benches{"fig23", "load_equalizer", "latency"};
    // composite: every combination of these.
    std::vector<std::string> schedules{"direct_send", "binary_swap", "radix_k"};
    std::vector<int> participants{2, 3, 4, 8};
    std::vector<std::string> sizes{"1280x1024", "2048x2048"};
    std::vector<std::string> ops{"depth", "alpha"};
    std::vector<std::string> densities{"dense", "sparse"};
    fs::path icet;  // icet-timing; empty: IceT is not run
    fs::path icet_build = fs::temp_directory_path() / "tessera-icet-build";
    std::vector<int> clients{1, 2, 3, 4};
    std::string vtk_backend = "egl";
    double seconds = 3;
    double warmup = 1;
    double orbit = 1;
    std::optional<std::uint32_t> latency;  // fig23; unset: each config's
    double lb_orbit = 0.05;
    // interactive: each config orbiting at full quality, then at this
    // quality, then moved and left to rest for its still.
    fs::path interactive_scene;
    std::vector<std::string> interactive_configs{"1-window.eqc", "DB-3-ds.eqc"};
    double resolution_scale = 0.5;
    double lod = 0.1;
    double sample_distance_scale = 2;
    unsigned still_after_ms = 300;
    int moves = 5;
    std::uint64_t lb_frames = 30;
    bool json = false;
    bool quick = false;
    std::string log_level = "warn";
};

// "WIDTHxHEIGHT", or std::invalid_argument naming `option`.
std::pair<int, int> parse_size(const std::string& text, const std::string& option);

// Fills `o` from the command line, --quick's cases and the defaults that
// depend on where this program lies. Returns the exit code when the
// program should stop instead: --help, or a flag it cannot take.
std::optional<int> parse_options(int argc, char** argv, Options& o);

}  // namespace tessera::bench
