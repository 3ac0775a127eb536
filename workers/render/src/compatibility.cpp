#include "tessera/render/compatibility.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/render/compound_check.hpp"
#include "tessera/render/pipeline.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"

namespace tessera::render {
namespace {

namespace fs = std::filesystem;

// Frames 0 and 1: a DPlex config's two phases.
constexpr std::uint64_t frames_rendered = 2;

std::string read_text(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error(file.string() + ": cannot open the config");
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

int draws_of(const core::FramePlan& plan) {
    int draws = 0;
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) draws += task.kind == core::TaskKind::draw;
    }
    return draws;
}

CompatibilityRow check(const fs::path& file, const std::shared_ptr<const SceneData>& scene) {
    CompatibilityRow row;
    row.config = file.filename().string();
    try {
        const core::ConfigFile config = core::parse_config(read_text(file), row.config);
        Pipeline pipeline(scene, Backend::synthetic);
        for (std::uint64_t frame = 0; frame < frames_rendered; ++frame) {
            core::PlanRequest request;
            plan_for(scene->scene(), request);
            request.frame = frame;
            request.camera = scene->scene().cameras.front().camera;
            const core::FramePlan plan = core::plan_frame(config, request);
            if (frame == 0) {
                row.draws = draws_of(plan);
                row.destinations = int(plan.destinations.size());
                check_compounds(scene->scene(), plan);
            }
            // Throws where a destination is left without its image.
            (void)pipeline.run(plan);
        }
        row.outcome = CompatibilityRow::Outcome::rendered;
    } catch (const core::UnsupportedError& e) {
        row.outcome = CompatibilityRow::Outcome::unsupported;
        row.reason = e.what();
    } catch (const std::exception& e) {
        row.outcome = CompatibilityRow::Outcome::refused;
        row.reason = e.what();
    }
    return row;
}

const char* outcome_name(CompatibilityRow::Outcome outcome) {
    switch (outcome) {
        case CompatibilityRow::Outcome::rendered:
            return "rendered";
        case CompatibilityRow::Outcome::unsupported:
            return "unsupported";
        case CompatibilityRow::Outcome::refused:
            return "refused";
    }
    return "refused";
}

// A table cell: no '|' or line break of its own.
std::string cell(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    std::string out;
    for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
}

}  // namespace

std::vector<CompatibilityRow> check_compatibility(const fs::path& folder, const fs::path& scene) {
    if (!fs::is_directory(folder)) {
        throw std::runtime_error(folder.string() + ": not a folder of configs");
    }
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder)) {
        if (entry.is_regular_file() && entry.path().extension() == ".eqc") {
            files.push_back(entry.path());
        }
    }
    std::sort(files.begin(), files.end());
    const auto data = std::make_shared<const SceneData>(load_scene(scene));
    std::vector<CompatibilityRow> rows;
    for (const auto& file : files) rows.push_back(check(file, data));
    return rows;
}

std::string compatibility_markdown(const std::vector<CompatibilityRow>& rows,
                                   const std::string& command) {
    const auto count = [&](CompatibilityRow::Outcome outcome) {
        return std::count_if(rows.begin(), rows.end(),
                             [&](const CompatibilityRow& r) { return r.outcome == outcome; });
    };
    std::string out = "# Equalizer compatibility\n\n";
    out += fmt::format(
        "Each config of the Equalizer distribution, parsed, planned and rendered (frames 0 and "
        "1, an image for every destination) on the synthetic backend. Made by\n\n    {}\n\n"
        "{} configs: {} rendered, {} name what the planner does not do yet (unsupported), {} "
        "refused for another reason.\n\n",
        command, rows.size(), count(CompatibilityRow::Outcome::rendered),
        count(CompatibilityRow::Outcome::unsupported), count(CompatibilityRow::Outcome::refused));
    out += "| config | draw tasks | destinations | outcome | why |\n";
    out += "|---|---:|---:|---|---|\n";
    for (const auto& row : rows) {
        const bool planned = row.outcome != CompatibilityRow::Outcome::unsupported;
        out += fmt::format("| {} | {} | {} | {} | {} |\n", cell(row.config),
                           planned ? std::to_string(row.draws) : "",
                           planned ? std::to_string(row.destinations) : "",
                           outcome_name(row.outcome), cell(row.reason));
    }
    return out;
}

}  // namespace tessera::render
