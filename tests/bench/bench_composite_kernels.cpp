// Compositing kernels against memcpy of the same bytes, and the whole
// direct-send composite of two frames.
//
// Bytes touched = inputs read + output written. Each iteration times the
// kernel and a memcpy that touches as many bytes (copies half of them)
// back to back, so machine noise hits both alike; `vs_memcpy` is the
// kernel's bytes per second over memcpy's. The reported time is the
// kernel's alone (manual time).
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <random>
#include <thread>
#include <vector>

#include "tessera/composite/alpha_composite.hpp"
#include "tessera/composite/communicator.hpp"
#include "tessera/composite/depth_composite.hpp"
#include "tessera/composite/direct_send.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/composite/tile_assembly.hpp"

namespace tessera::composite {
namespace {

using Clock = std::chrono::steady_clock;

// Every pixel differs from the clear value, so no kernel skips anything.
Image full_image(int w, int h, ColorFormat format, bool depth, std::uint32_t seed) {
    Image image = make_image({0, 0, w, h}, format, depth);
    std::mt19937 rng(seed);
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    for (std::size_t i = 0; i < pixels; ++i) {
        const float a = 0.1f + 0.9f * unit(rng);
        const float rgba[4] = {a * unit(rng), a * unit(rng), a * unit(rng), a};
        for (int c = 0; c < 4; ++c) {
            switch (format) {
                case ColorFormat::rgba8:
                    image.color[4 * i + c] = static_cast<std::uint8_t>(rgba[c] * 255.f + 0.5f);
                    break;
                case ColorFormat::rgba32f:
                    std::memcpy(&image.color[16 * i + 4 * c], &rgba[c], 4);
                    break;
                case ColorFormat::rgba16f:
                case ColorFormat::none:
                    break;
            }
        }
        if (depth) image.depth[i] = 0.1f + 0.8f * unit(rng);
    }
    if (format == ColorFormat::rgba16f) {
        image = convert_color(full_image(w, h, ColorFormat::rgba32f, depth, seed), format);
    }
    update_roi(image);
    return image;
}

// A shaded sphere over a cleared background, as a render of part of the
// data looks: about half of the pixels differ from the clear value.
Image sphere_image(int w, int h, ColorFormat format, bool depth, float cx, std::uint32_t seed) {
    Image image = make_image({0, 0, w, h}, format, depth);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    const float radius = 0.4f * static_cast<float>(h);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const float dx = (static_cast<float>(x) - cx * static_cast<float>(w)) / radius;
            const float dy = (static_cast<float>(y) - 0.5f * static_cast<float>(h)) / radius;
            const float r2 = dx * dx + dy * dy;
            if (r2 >= 1.f) continue;
            const auto i = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                           static_cast<std::size_t>(x);
            const float shade = std::sqrt(1.f - r2);
            const float a = depth ? 1.f : 0.3f + 0.5f * shade;
            for (int c = 0; c < 3; ++c) {
                image.color[4 * i + c] =
                    static_cast<std::uint8_t>(a * shade * (0.5f + 0.5f * unit(rng)) * 255.f);
            }
            image.color[4 * i + 3] = static_cast<std::uint8_t>(a * 255.f + 0.5f);
            if (depth) image.depth[i] = 0.5f - 0.3f * shade;
        }
    }
    update_roi(image);
    return image;
}

double thread_cpu_seconds() {
    timespec now{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

int all_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

// Runs `kernel` against a memcpy touching `bytes` bytes, as described at
// the top of the file.
template <typename Kernel>
void measure(benchmark::State& state, std::size_t pixels, std::size_t bytes, Kernel&& kernel) {
    std::vector<std::uint8_t> from(bytes / 2, 1), to(bytes / 2, 0);
    double memcpy_seconds = 0, kernel_seconds = 0;
    for (auto _ : state) {
        const auto t0 = Clock::now();
        std::memcpy(to.data(), from.data(), to.size());
        benchmark::DoNotOptimize(to.data());
        benchmark::ClobberMemory();
        const auto t1 = Clock::now();
        kernel();
        benchmark::ClobberMemory();
        const auto t2 = Clock::now();
        const double k = std::chrono::duration<double>(t2 - t1).count();
        memcpy_seconds += std::chrono::duration<double>(t1 - t0).count();
        kernel_seconds += k;
        state.SetIterationTime(k);
    }
    const auto iterations = static_cast<double>(state.iterations());
    state.SetBytesProcessed(static_cast<std::int64_t>(bytes) * state.iterations());
    state.counters["Mpixel/s"] = benchmark::Counter(static_cast<double>(pixels) * iterations / 1e6,
                                                    benchmark::Counter::kIsRate);
    state.counters["vs_memcpy"] = memcpy_seconds / kernel_seconds;
    state.counters["threads"] = static_cast<double>(state.range(2));
}

void BM_TileAssembly(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const int threads = static_cast<int>(state.range(2));
    const Image tile = full_image(w, h, ColorFormat::rgba8, false, 1);
    Image destination = make_image({0, 0, w, h}, ColorFormat::rgba8, false);
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    measure(state, pixels, 2 * 4 * pixels, [&] { assemble_tile(tile, destination, threads); });
}

void BM_DepthComposite(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const int threads = static_cast<int>(state.range(2));
    const Image a = full_image(w, h, ColorFormat::rgba8, true, 2);
    const Image b = full_image(w, h, ColorFormat::rgba8, true, 3);
    Image out = make_image({0, 0, w, h}, ColorFormat::rgba8, true);
    const std::vector<CompositeInput> inputs{{&a, 0}, {&b, 1}};
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    // rgba8 color and float depth: 8 bytes a pixel, two read, one written.
    measure(state, pixels, 3 * 8 * pixels, [&] { composite_depth(inputs, out, threads); });
}

void alpha(benchmark::State& state, ColorFormat format, Accumulation accumulation) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const int threads = static_cast<int>(state.range(2));
    const Image back = full_image(w, h, format, false, 4);
    const Image front = full_image(w, h, format, false, 5);
    Image out = make_image({0, 0, w, h}, format, false);
    const std::vector<CompositeInput> inputs{{&back, 0}, {&front, 1}};
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    measure(state, pixels, 3 * bytes_per_pixel(format) * pixels,
            [&] { composite_alpha(inputs, out, accumulation, threads); });
}

void BM_AlphaComposite8(benchmark::State& state) {
    alpha(state, ColorFormat::rgba8, Accumulation::rgba8);
}
void BM_AlphaCompositeFloat32(benchmark::State& state) {
    alpha(state, ColorFormat::rgba32f, Accumulation::float32);
}
void BM_AlphaCompositeFloat16(benchmark::State& state) {
    alpha(state, ColorFormat::rgba16f, Accumulation::float32);
}

// The worst case: a blank image, so every byte of color and depth is read.
void BM_RoiDetection(benchmark::State& state) {
    const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
    const int threads = static_cast<int>(state.range(2));
    const Image image = make_image({0, 0, w, h}, ColorFormat::rgba8, true);
    const std::size_t pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    measure(state, pixels, 8 * pixels,
            [&] { benchmark::DoNotOptimize(detect_roi(image, threads)); });
}

void kernel_args(benchmark::internal::Benchmark* b) {
    for (auto [w, h] : {std::pair{1280, 1024}, std::pair{1920, 1080}}) {
        b->Args({w, h, 1});
        if (all_threads() > 1) b->Args({w, h, all_threads()});
    }
    b->ArgNames({"w", "h", "threads"})->UseManualTime()->Unit(benchmark::kMicrosecond);
}

BENCHMARK(BM_TileAssembly)->Apply(kernel_args);
BENCHMARK(BM_DepthComposite)->Apply(kernel_args);
BENCHMARK(BM_AlphaComposite8)->Apply(kernel_args);
BENCHMARK(BM_AlphaCompositeFloat32)->Apply(kernel_args);
BENCHMARK(BM_AlphaCompositeFloat16)->Apply(kernel_args);
BENCHMARK(BM_RoiDetection)->Apply(kernel_args);

// Two participants, one thread each, from their images to the composite
// on rank 0: handing over the bands, compositing, and gathering. range(0)
// = 1: every pixel covered; 0: a sphere per participant over a cleared
// background. Includes starting the participant threads each frame; each
// participant keeps its result across frames, as a channel does. In the
// same run, back to back with each frame, a memcpy of one image's bytes
// (its color and depth): `vs_memcpy` is that memcpy's time over the
// frame's, and `memcpy_ms` its time, so a loaded machine shows in both.
// `rank0_cpu_ms` and `rank1_cpu_ms` are each participant's CPU time per
// frame: on a machine shared with other work the frame's wall time can
// exceed them by far, while they stay what the composite itself costs.
void direct_send_frame(benchmark::State& state, CompositeOp op) {
    const bool full = state.range(0) == 1;
    const bool depth = op == CompositeOp::depth;
    std::vector<Image> images;
    for (int r = 0; r < 2; ++r) {
        const auto seed = static_cast<std::uint32_t>(10 + r);
        images.push_back(
            full ? full_image(1280, 1024, ColorFormat::rgba8, depth, seed)
                 : sphere_image(1280, 1024, ColorFormat::rgba8, depth, r == 0 ? 0.4f : 0.6f, seed));
    }
    const std::size_t bytes = images[0].color.size() + sizeof(float) * images[0].depth.size();
    std::vector<std::uint8_t> from(bytes, 1), to(bytes, 0);
    std::vector<Image> results(images.size());
    double memcpy_seconds = 0, frame_seconds = 0;
    std::array<double, 2> cpu_seconds{0, 0};
    for (auto _ : state) {
        const auto t0 = Clock::now();
        std::memcpy(to.data(), from.data(), to.size());
        benchmark::DoNotOptimize(to.data());
        benchmark::ClobberMemory();
        const auto t1 = Clock::now();
        run_participants(2, [&](Communicator& c) {
            const auto rank = static_cast<std::size_t>(c.rank());
            const double begin = thread_cpu_seconds();
            direct_send(c, images[rank], op, results[rank]);
            cpu_seconds[rank] += thread_cpu_seconds() - begin;
        });
        benchmark::DoNotOptimize(results[0].color.data());
        const auto t2 = Clock::now();
        memcpy_seconds += std::chrono::duration<double>(t1 - t0).count();
        const double frame = std::chrono::duration<double>(t2 - t1).count();
        frame_seconds += frame;
        state.SetIterationTime(frame);
    }
    const auto iterations = static_cast<double>(state.iterations());
    state.counters["frames/s"] = benchmark::Counter(iterations / frame_seconds);
    state.counters["memcpy_ms"] = 1e3 * memcpy_seconds / iterations;
    state.counters["vs_memcpy"] = memcpy_seconds / frame_seconds;
    state.counters["rank0_cpu_ms"] = 1e3 * cpu_seconds[0] / iterations;
    state.counters["rank1_cpu_ms"] = 1e3 * cpu_seconds[1] / iterations;
}

void BM_DirectSendDepth2x1280x1024(benchmark::State& state) {
    direct_send_frame(state, CompositeOp::depth);
}
void BM_DirectSendAlpha2x1280x1024(benchmark::State& state) {
    direct_send_frame(state, CompositeOp::alpha);
}

BENCHMARK(BM_DirectSendDepth2x1280x1024)
    ->ArgName("full")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();
BENCHMARK(BM_DirectSendAlpha2x1280x1024)
    ->ArgName("full")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();

}  // namespace
}  // namespace tessera::composite
