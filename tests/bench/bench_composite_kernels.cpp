// Compositing kernels against memcpy of the same bytes; whole schedules
// run as sessions run them in tessera-bench-pipeline.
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
#include <random>
#include <thread>
#include <vector>

#include "tessera/composite/alpha_composite.hpp"
#include "tessera/composite/depth_composite.hpp"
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

}  // namespace
}  // namespace tessera::composite
