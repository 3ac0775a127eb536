// tessera-bench-render-accuracy: what each rendering knob costs in time per
// frame, with the picture it gives, for render_accuracy.py to measure
// against a reference rendered at a finer setting. Real data sets: the
// dragon (anti-aliasing, shadow map size, ambient occlusion samples,
// resolution scale), the MRI head and the frog's labels (volume sample
// distance). A scene whose data is not installed is skipped, saying so.
//
// A frame is what one window of configs/1-window.eqc does for it: clear,
// draw, read back the color. Its time is the wall time of the frame, the
// median of --repeats frames after one that warms caches and shaders; each
// frame nudges the near plane by 1e-7 so that it is drawn, not kept.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/compound_check.hpp"
#include "tessera/render/image_file.hpp"
#include "tessera/render/pipeline.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"

namespace tessera::render {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// One setting of a knob: what it changes in the scene file, the fraction
// of the window's size it renders at, and the fraction of the meshes'
// triangles it draws (an interactive frame's level of detail).
struct Setting {
    std::string label;
    double value = 0;
    std::function<void(json&)> apply;
    double scale = 1;
    double lod = 1;
};

struct Knob {
    std::string name;
    std::string scene;  // file in configs/scenes
    std::string camera;
    std::vector<Setting> settings;
    Setting reference;
};

json effect(const std::string& name, json parameters = json::object()) {
    parameters["name"] = name;
    return parameters;
}

void add_effect(json& scene, json entry) { scene["effects"].push_back(std::move(entry)); }

Setting sample_distance(double d) {
    return {fmt::format("sample distance {:g}", d), d, [d](json& s) {
                for (auto& v : s["volumes"]) v["sample_distance"] = d;
            }};
}

std::vector<Knob> knobs() {
    std::vector<Knob> k;
    {
        Knob aa{"anti-aliasing", "dragon.json", "front", {}, {}};
        aa.settings.push_back({"none", 0, [](json&) {}});
        aa.settings.push_back({"FXAA", 0, [](json& s) { add_effect(s, "fxaa"); }});
        for (int n : {2, 4}) {
            aa.settings.push_back({"MSAA " + std::to_string(n), double(n), [n](json& s) {
                                       add_effect(s, effect("anti_aliasing", {{"samples", n}}));
                                   }});
        }
        // Sixteen samples a pixel: MSAA 4 at twice the size, averaged down.
        aa.reference = {"MSAA 4 at 2x size", 16,
                        [](json& s) {
                            add_effect(s, effect("anti_aliasing", {{"samples", 4}}));
                        },
                        2};
        k.push_back(std::move(aa));
    }
    {
        Knob shadows{"shadow map size", "dragon.json", "front", {}, {}};
        auto size = [](int texels) {
            return Setting{std::to_string(texels) + " texels", double(texels), [texels](json& s) {
                               add_effect(s, effect("shadows", {{"map_size", texels}}));
                           }};
        };
        for (int t : {256, 512, 1024, 2048, 4096}) shadows.settings.push_back(size(t));
        shadows.reference = size(8192);
        k.push_back(std::move(shadows));
    }
    {
        Knob ao{"ambient occlusion samples", "dragon.json", "front", {}, {}};
        auto kernel = [](int n) {
            return Setting{std::to_string(n) + " samples", double(n), [n](json& s) {
                               add_effect(s, effect("ambient_occlusion",
                                                    {{"kernel_size", n}, {"radius", 0.03}}));
                           }};
        };
        for (int n : {4, 8, 16, 32, 64}) ao.settings.push_back(kernel(n));
        ao.reference = kernel(512);
        k.push_back(std::move(ao));
    }
    {
        Knob scale{"resolution scale", "dragon.json", "front", {}, {}};
        for (double f : {0.25, 0.5, 0.75}) {
            scale.settings.push_back({fmt::format("scale {:g}", f), f, [](json&) {}, f});
        }
        scale.reference = {"scale 1", 1, [](json&) {}};
        k.push_back(std::move(scale));
    }
    {
        Knob lod{"level of detail", "dragon.json", "front", {}, {}};
        for (double f : {0.01, 0.03, 0.1, 0.3}) {
            lod.settings.push_back({fmt::format("lod {:g}", f), f, [](json&) {}, 1, f});
        }
        lod.reference = {"lod 1", 1, [](json&) {}};
        k.push_back(std::move(lod));
    }
    for (const auto& [scene, camera] : {std::pair{"head.json", "front"}, {"frog.json", "top"}}) {
        Knob volume{"volume sample distance", scene, camera, {}, {}};
        for (double d : {4., 2., 1., 0.5, 0.25}) volume.settings.push_back(sample_distance(d));
        volume.reference = sample_distance(0.0625);
        k.push_back(std::move(volume));
    }
    return k;
}

std::string read_text(const fs::path& file) {
    std::ifstream in(file);
    if (!in) throw std::runtime_error(file.string() + ": cannot read");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

struct Measured {
    std::vector<double> ms;
    TaskStatistics draw;
    bool ambient_occlusion = false;  // the frame was darkened by its occlusion
    bool fxaa = false;               // the frame was filtered by FXAA
};

// Renders `frames` frames of the setting and writes the last to `png`.
Measured measure(const json& scene_json, const fs::path& scenes, const core::ConfigFile& config,
                 const Knob& knob, const Setting& setting, core::PixelViewport size, int repeats,
                 Backend backend, const fs::path& png) {
    json s = scene_json;
    if (!s.contains("effects")) s["effects"] = json::array();
    setting.apply(s);
    auto data = std::make_shared<const SceneData>(parse_scene(s.dump(), knob.scene, scenes),
                                                  setting.lod);
    // The coarse meshes are drawn in frames planned as interactive; the
    // effects stay, so that the level of detail alone is measured.
    Pipeline pipeline(data, backend, false, InteractiveQuality{1, true});
    core::PlanRequest request;
    plan_for(data->scene(), request);
    request.interactive = setting.lod < 1;
    request.camera = data->scene().camera(knob.camera);
    request.window = core::PixelViewport{0, 0, int(std::lround(size.w * setting.scale)),
                                         int(std::lround(size.h * setting.scale))};
    Measured m;
    FrameResult last;
    for (int f = 0; f <= repeats; ++f) {
        request.frame = std::uint64_t(f);
        request.near = 0.1 + 1e-7 * (f % 2);
        const core::FramePlan plan = core::plan_frame(config, request);
        const auto start = std::chrono::steady_clock::now();
        last = pipeline.run(plan);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count();
        if (f > 0) m.ms.push_back(ms);
    }
    for (const auto& t : last.statistics) {
        if (t.kind == core::TaskKind::draw) m.draw = t;
    }
    m.ambient_occlusion = last.destinations.at(0).ambient_occlusion;
    m.fxaa = last.destinations.at(0).fxaa;
    write_color(last.destinations.at(0).image, png);
    return m;
}

json row(const Setting& setting, const Measured& m, const std::string& image) {
    std::vector<double> sorted = m.ms;
    std::sort(sorted.begin(), sorted.end());
    return {{"label", setting.label},
            {"value", setting.value},
            {"scale", setting.scale},
            {"image", image},
            {"ms_median", sorted[sorted.size() / 2]},
            {"ms_min", sorted.front()},
            {"drawn",
             {{"samples", m.draw.samples},
              {"shadows", m.draw.shadows},
              {"ambient_occlusion", m.ambient_occlusion},
              {"fxaa", m.fxaa}}}};
}

int run(int argc, char** argv) {
    CLI::App app{"time per frame and picture of each rendering knob's settings"};
    fs::path out = fs::path(TESSERA_BENCH_OUT_DIR) / "render_accuracy";
    std::string size_text = "1280x1024";
    int repeats = 3;
    std::string backend_name = "egl";
    std::vector<std::string> only;
    app.add_option("--out", out, "folder for render_accuracy.json and the images");
    app.add_option("--size", size_text, "window size WIDTHxHEIGHT");
    app.add_option("--repeats", repeats, "timed frames per setting (after one warm-up)")
        ->check(CLI::PositiveNumber);
    app.add_option("--backend", backend_name, "egl or osmesa");
    app.add_option("--knobs", only, "only these knobs (names as in the table)");
    CLI11_PARSE(app, argc, argv);
    const auto x = size_text.find('x');
    if (x == std::string::npos) throw std::invalid_argument("--size: expected WIDTHxHEIGHT");
    const core::PixelViewport size{0, 0, std::stoi(size_text.substr(0, x)),
                                   std::stoi(size_text.substr(x + 1))};
    const Backend backend = parse_backend(backend_name);
    const fs::path source(TESSERA_SOURCE_DIR);
    const fs::path scenes = source / "configs" / "scenes";
    const core::ConfigFile config =
        core::parse_config(read_text(source / "configs" / "1-window.eqc"), "configs/1-window.eqc");
    fs::create_directories(out);

    json result = {{"size", {size.w, size.h}},
                   {"backend", backend_name},
                   {"repeats", repeats},
                   {"knobs", json::array()}};
    int index = 0;
    for (const Knob& knob : knobs()) {
        ++index;
        if (!only.empty() && std::find(only.begin(), only.end(), knob.name) == only.end()) continue;
        const json scene_json = json::parse(read_text(scenes / knob.scene));
        const std::string stem = std::to_string(index) + "-" + fs::path(knob.scene).stem().string();
        json entry = {{"knob", knob.name}, {"scene", knob.scene}, {"settings", json::array()}};
        try {
            const std::string ref_image = stem + "-reference.png";
            const Measured ref = measure(scene_json, scenes, config, knob, knob.reference, size,
                                         repeats, backend, out / ref_image);
            entry["reference"] = row(knob.reference, ref, ref_image);
            for (std::size_t i = 0; i < knob.settings.size(); ++i) {
                const Setting& s = knob.settings[i];
                const std::string image = stem + "-" + std::to_string(i) + ".png";
                const Measured m = measure(scene_json, scenes, config, knob, s, size, repeats,
                                           backend, out / image);
                entry["settings"].push_back(row(s, m, image));
                spdlog::info("{} ({}): {}: {:.1f} ms", knob.name, knob.scene, s.label,
                             entry["settings"].back()["ms_median"].get<double>());
            }
        } catch (const SceneError& e) {
            spdlog::warn("{} ({}): skipped: {}", knob.name, knob.scene, e.what());
            continue;
        }
        result["knobs"].push_back(std::move(entry));
    }
    std::ofstream(out / "render_accuracy.json") << result.dump(2) << "\n";
    spdlog::info("wrote {}", (out / "render_accuracy.json").string());
    return 0;
}

}  // namespace
}  // namespace tessera::render

int main(int argc, char** argv) {
    try {
        return tessera::render::run(argc, argv);
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
        return 1;
    }
}
