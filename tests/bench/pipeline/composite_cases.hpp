// The compositing bench's cases: a sort-last session of n synthetic
// channels under one schedule, drawn once (the camera holds still, so every
// later draw is skipped as unchanged and a frame costs readback, transfer
// and compositing alone); the memcpy bound of the bytes it moves; and IceT's
// SimpleTiming on the same size, rank count, operation and density.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace tessera::bench {

struct CompositeCase {
    std::string schedule;  // direct_send, binary_swap, radix_k
    int participants = 4;
    int width = 1280;
    int height = 1024;
    std::string op = "depth";       // depth or alpha
    std::string density = "dense";  // dense or sparse
};

// The .eqc: `participants` nodes of one pipe and window each, child i on
// channel i + 1 drawing the i-th of equal data ranges, composited into
// channel1 under the case's schedule; depth frames carry COLOR DEPTH, alpha
// frames COLOR.
std::string composite_config(const CompositeCase& c);

// The scene: synthetic coverage `dense` or `sparse` (scene.hpp), opaque for
// depth, translucent for alpha.
std::string composite_scene(const CompositeCase& c);

// Bytes per second of one memcpy of `bytes` bytes, the best of a few:
// what moving a frame's bytes once would cost on this machine now.
double memcpy_bandwidth(std::size_t bytes);

// IceT's frame time for the case, run through ../shared/peers/icet's
// icet-timing (`script`, building into `build_dir` the first time): its
// radix-k for direct send and radix-k, bswapfold for binary swap. Empty,
// with the reason in `why`, when the script or mpirun is missing or the run
// fails.
std::optional<double> icet_frame_ms(const std::filesystem::path& script,
                                    const std::filesystem::path& build_dir, const CompositeCase& c,
                                    std::string& why);

}  // namespace tessera::bench
