// Draw and readback time per task at 1280x1024, per backend: a 1M-triangle
// mesh, a tile against its area (culling), a range against its size, what
// anti-aliasing costs, and a volume's sample distance against its accuracy.
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>

#include "tessera/core/matrix.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/window.hpp"

namespace tessera::render {
namespace {

using core::PixelViewport;
using core::PlanTask;
using core::TaskKind;

constexpr PixelViewport full{0, 0, 1280, 1024};

std::shared_ptr<const SceneData> scene(const std::string& json) {
    static std::map<std::string, std::shared_ptr<const SceneData>> loaded;
    auto& s = loaded[json];
    if (!s) s = std::make_shared<const SceneData>(parse_scene(json, "bench.json", "."));
    return s;
}

const std::string mesh = R"({"effects": ["lighting"],
    "meshes": [{"shape": "wave", "triangles": 1000000}],
    "cameras": [{"name": "oblique", "position": [0, -1.6, 1.4], "view_up": [0, 0, 1]}]})";
const std::string mesh_aa = R"({"effects": ["lighting", "anti_aliasing"],
    "meshes": [{"shape": "wave", "triangles": 1000000}],
    "cameras": [{"name": "oblique", "position": [0, -1.6, 1.4], "view_up": [0, 0, 1]}]})";
std::string volume(double sample_distance) {
    return R"({"volumes": [{"dimensions": [128, 128, 128], "sample_distance": )" +
           std::to_string(sample_distance) + R"(, "transfer_function": {
      "color": [[0, 0, 0, 0], [100, 0.9, 0.4, 0.1], [180, 1, 0.9, 0.5], [255, 1, 1, 1]],
      "opacity": [[0, 0], [60, 0], [120, 0.05], [255, 0.3]]}}]})";
}

PlanTask task(TaskKind kind, PixelViewport tile, const Scene& s, int frame) {
    PlanTask t;
    t.kind = kind;
    t.pixel_viewport = tile;
    t.destination_viewport = tile;
    const double l = -0.064, r = 0.064, b = -0.0512, top = 0.0512;
    // The frame nudges the near plane so that every iteration really draws.
    t.frustum = {l + (r - l) * tile.x / full.w,   l + (r - l) * (tile.x + tile.w) / full.w,
                 b + (top - b) * tile.y / full.h, b + (top - b) * (tile.y + tile.h) / full.h,
                 0.1 + 1e-7 * (frame % 2),        100};
    const auto& c = s.cameras.front().camera;
    t.view_matrix = core::look_at(c.position, c.focal_point, c.view_up);
    return t;
}

void draw(benchmark::State& state, const std::string& json, Backend backend, PixelViewport tile,
          core::Range range) {
    const auto data = scene(json);
    Window window(backend, full, data, "bench");
    int frame = 0;
    std::size_t drawn = 0, pieces = 0;
    for (auto _ : state) {
        TaskStatistics stats;
        window.execute(task(TaskKind::clear, tile, data->scene(), frame), stats);
        auto t = task(TaskKind::draw, tile, data->scene(), frame++);
        t.range = range;
        window.execute(t, stats);
        // Reading one pixel waits for the draw to finish on llvmpipe.
        auto r = task(TaskKind::readback, {tile.x, tile.y, 1, 1}, data->scene(), frame);
        r.buffers = core::Buffer::color;
        window.execute(r, stats);
        drawn = stats.pieces_drawn;
        pieces = stats.pieces;
    }
    state.counters["pieces"] = double(pieces);
    state.counters["pieces_drawn"] = double(drawn);
    state.counters["triangles"] = double(data->triangles()) * (range.end - range.start);
}

void readback(benchmark::State& state, Backend backend, core::BufferMask buffers) {
    const auto data = scene(mesh);
    Window window(backend, full, data, "bench");
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, full, data->scene(), 0), stats);
    window.execute(task(TaskKind::draw, full, data->scene(), 0), stats);
    auto r = task(TaskKind::readback, full, data->scene(), 0);
    r.buffers = buffers;
    for (auto _ : state) benchmark::DoNotOptimize(window.execute(r, stats));
    state.SetBytesProcessed(std::int64_t(state.iterations()) * full.area() *
                            (buffers.has(core::Buffer::depth) ? 8 : 4));
}

double psnr(const composite::Image& a, const composite::Image& b) {
    double squared = 0;
    for (std::size_t i = 0; i < a.color.size(); ++i) {
        const double e = double(a.color[i]) - double(b.color[i]);
        squared += e * e;
    }
    const double mse = squared / double(a.color.size());
    return mse == 0 ? 99 : 10 * std::log10(255 * 255 / mse);
}

composite::Image render(Window& window, const Scene& s, int frame) {
    TaskStatistics stats;
    window.execute(task(TaskKind::clear, full, s, frame), stats);
    window.execute(task(TaskKind::draw, full, s, frame), stats);
    auto r = task(TaskKind::readback, full, s, frame);
    r.buffers = core::Buffer::color;
    return *window.execute(r, stats);
}

// Accuracy against time: PSNR of a sample distance against a quarter-voxel
// reference.
void volume_sample_distance(benchmark::State& state, double sample_distance) {
    static composite::Image reference;
    if (reference.color.empty()) {
        const auto ref = scene(volume(0.25));
        Window window(Backend::egl, full, ref, "reference");
        reference = render(window, ref->scene(), 0);
    }
    const auto data = scene(volume(sample_distance));
    Window window(Backend::egl, full, data, "bench");
    composite::Image image;
    int frame = 0;
    for (auto _ : state) image = render(window, data->scene(), frame++);
    state.counters["psnr_db"] = psnr(image, reference);
    state.counters["voxels"] = double(data->voxels());
}

void register_all() {
    for (Backend backend : {Backend::egl, Backend::osmesa}) {
        const std::string b(to_string(backend));
        benchmark::RegisterBenchmark(("draw/1M_triangles/" + b).c_str(), draw, mesh, backend, full,
                                     core::Range{0, 1});
        benchmark::RegisterBenchmark(("readback/rgba8/" + b).c_str(), readback, backend,
                                     core::BufferMask(core::Buffer::color));
        benchmark::RegisterBenchmark(("readback/rgba8+depth/" + b).c_str(), readback, backend,
                                     core::BufferMask(core::Buffer::color) | core::Buffer::depth);
    }
    for (int parts : {2, 4}) {
        const PixelViewport tile{0, 0, full.w / parts, full.h / parts};
        benchmark::RegisterBenchmark(("draw/tile_1/" + std::to_string(parts * parts)).c_str(), draw,
                                     mesh, Backend::egl, tile, core::Range{0, 1});
    }
    for (double size : {0.25, 0.5}) {
        benchmark::RegisterBenchmark(("draw/range/" + std::to_string(size).substr(0, 4)).c_str(),
                                     draw, mesh, Backend::egl, full, core::Range{0, size});
    }
    benchmark::RegisterBenchmark("draw/1M_triangles/egl/anti_aliasing", draw, mesh_aa, Backend::egl,
                                 full, core::Range{0, 1});
    for (double sd : {0.5, 1.0, 2.0}) {
        benchmark::RegisterBenchmark(
            ("volume_128/sample_distance/" + std::to_string(sd).substr(0, 3)).c_str(),
            volume_sample_distance, sd);
    }
}

}  // namespace
}  // namespace tessera::render

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    tessera::render::register_all();
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
