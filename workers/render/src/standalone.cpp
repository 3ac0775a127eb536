#include "tessera/render/standalone.hpp"

#include <spdlog/spdlog.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "tessera/core/frame_plan_json.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/compound_check.hpp"
#include "tessera/render/image_file.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"

namespace tessera::render {
namespace {

std::string read_text(const std::filesystem::path& file, const char* what) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(file.string() + ": cannot open the " + what);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

}  // namespace

core::PixelViewport parse_window_size(const std::string& text) {
    static const std::regex size(R"((\d{1,5})x(\d{1,5}))");
    std::smatch m;
    if (!std::regex_match(text, m, size) || std::stoi(m[1]) == 0 || std::stoi(m[2]) == 0) {
        throw std::invalid_argument("--window: got \"" + text +
                                    "\", expected WIDTHxHEIGHT such as 1280x1024");
    }
    return {0, 0, std::stoi(m[1]), std::stoi(m[2])};
}

std::string statistics_json(const std::vector<FrameResult>& frames) {
    nlohmann::json out;
    out["frames"] = nlohmann::json::array();
    nlohmann::json totals = {{"draws", 0},           {"draws_unchanged", 0},
                             {"color_readbacks", 0}, {"depth_readbacks", 0},
                             {"alpha_readbacks", 0}, {"multisampled_draws", 0},
                             {"pieces", 0},          {"pieces_culled", 0}};
    for (std::size_t f = 0; f < frames.size(); ++f) {
        nlohmann::json tasks = nlohmann::json::array();
        for (const TaskStatistics& s : frames[f].statistics) {
            nlohmann::json t = {
                {"channel", s.channel},
                {"compound", s.compound},
                {"kind", core::task_name(s.kind)},
                {"eye", core::eye_name(s.eye)},
                {"range", {s.range.start, s.range.end}},
                {"pixel_viewport",
                 {s.pixel_viewport.x, s.pixel_viewport.y, s.pixel_viewport.w, s.pixel_viewport.h}},
                {"seconds", s.seconds}};
            if (s.kind == core::TaskKind::draw) {
                t["unchanged"] = s.unchanged;
                t["pieces"] = s.pieces;
                t["pieces_drawn"] = s.pieces_drawn;
                t["triangles"] = s.triangles;
                t["interactive"] = s.interactive;
                t["samples"] = s.samples;
                t["lighting"] = s.lighting;
                t["depth_peeling"] = s.depth_peeling;
                t["shadows"] = s.shadows;
                totals[s.unchanged ? "draws_unchanged" : "draws"] =
                    totals[s.unchanged ? "draws_unchanged" : "draws"].get<int>() + 1;
                if (s.samples > 0) {
                    totals["multisampled_draws"] = totals["multisampled_draws"].get<int>() + 1;
                }
                if (!s.unchanged) {
                    totals["pieces"] = totals["pieces"].get<std::size_t>() + s.pieces;
                    totals["pieces_culled"] =
                        totals["pieces_culled"].get<std::size_t>() + (s.pieces - s.pieces_drawn);
                }
            }
            if (s.kind == core::TaskKind::readback) {
                t["color"] = s.color;
                t["depth"] = s.depth;
                t["alpha"] = s.alpha;
                t["pixels_read"] = s.pixels_read;
                for (auto [flag, name] :
                     {std::pair{s.color, "color_readbacks"}, std::pair{s.depth, "depth_readbacks"},
                      std::pair{s.alpha, "alpha_readbacks"}}) {
                    if (flag) totals[name] = totals[name].get<int>() + 1;
                }
            }
            tasks.push_back(std::move(t));
        }
        nlohmann::json destinations = nlohmann::json::array();
        for (const DestinationImage& d : frames[f].destinations) {
            destinations.push_back({{"destination", d.destination},
                                    {"eye", core::eye_name(d.eye)},
                                    {"seconds", d.seconds},
                                    {"ambient_occlusion", d.ambient_occlusion},
                                    {"fxaa", d.fxaa}});
        }
        out["frames"].push_back(
            {{"frame", f}, {"tasks", std::move(tasks)}, {"destinations", std::move(destinations)}});
    }
    out["totals"] = totals;
    return out.dump(2);
}

std::vector<FrameResult> render_standalone(const RenderOptions& options) {
    if (options.frames < 1) {
        throw std::invalid_argument("--frames: got " + std::to_string(options.frames) +
                                    ", expected at least 1");
    }
    const core::ConfigFile config =
        core::parse_config(read_text(options.config, "config"), options.config.string());
    Scene scene = load_scene(options.scene);
    const core::Camera camera =
        options.camera.empty() ? scene.cameras.front().camera : scene.camera(options.camera);
    spdlog::info("scene {}: {} mesh(es), {} volume(s); loading", scene.name, scene.meshes.size(),
                 scene.volumes.size());
    auto data = std::make_shared<const SceneData>(std::move(scene));
    spdlog::info("scene loaded: {} triangles, {} voxels", data->triangles(), data->voxels());

    Pipeline pipeline(data, options.backend);
    std::vector<FrameResult> frames;
    for (int f = 0; f < options.frames; ++f) {
        core::PlanRequest request;
        plan_for(data->scene(), request);
        request.frame = std::uint64_t(f);
        request.camera = camera;
        request.window = options.window;
        const core::FramePlan plan = core::plan_frame(config, request);
        if (f == 0) check_compounds(data->scene(), plan);
        frames.push_back(pipeline.run(plan));
        double seconds = 0;
        for (const auto& s : frames.back().statistics) seconds += s.seconds;
        spdlog::info("frame {}: {} tasks, {:.1f} ms of task time", f,
                     frames.back().statistics.size(), seconds * 1e3);
    }
    const FrameResult& last = frames.back();
    if (last.destinations.empty()) throw std::runtime_error("the plan has no destination");
    // The first destination; a stereo one also writes its right eye to
    // FILE-right.EXT.
    for (const DestinationImage& shown : last.destinations) {
        if (shown.destination != 0) continue;
        const bool right = shown.eye == core::Eye::right;
        auto named = [&](std::filesystem::path file) {
            if (right)
                file.replace_filename(file.stem().string() + "-right" + file.extension().string());
            return file;
        };
        if (!options.out.empty()) {
            write_color(shown.image, named(options.out));
            spdlog::info("wrote {}", named(options.out).string());
        }
        if (!options.depth_out.empty()) {
            write_depth(shown.image, named(options.depth_out));
            spdlog::info("wrote {}", named(options.depth_out).string());
        }
    }
    if (!options.stats.empty()) {
        std::ofstream out(options.stats);
        out << statistics_json(frames) << "\n";
        if (!out) throw std::runtime_error(options.stats.string() + ": cannot write statistics");
    }
    return frames;
}

}  // namespace tessera::render
