// `tessera-worker render`: plan every frame of a config and execute it in
// this process (pipeline.hpp), then write the last frame's destination.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tessera/core/pixel_viewport.hpp"
#include "tessera/render/context.hpp"
#include "tessera/render/pipeline.hpp"

namespace tessera::render {

struct RenderOptions {
    std::filesystem::path config;
    std::filesystem::path scene;
    int frames = 1;
    std::optional<core::PixelViewport> window;  // every window this size (w, h)
    std::string camera;                         // a preset of the scene; empty: its first
    Backend backend = Backend::egl;
    std::filesystem::path out;        // the first destination's color
    std::filesystem::path depth_out;  // its depth, when set
    std::filesystem::path stats;      // task statistics as JSON, when set
};

// "WxH" → {0, 0, W, H}; throws std::invalid_argument naming the text.
core::PixelViewport parse_window_size(const std::string& text);

// The statistics of every frame as JSON: per task what was done and what
// was skipped, plus totals.
std::string statistics_json(const std::vector<FrameResult>& frames);

// Renders; returns every frame's result. Throws ConfigError, SceneError or
// std::runtime_error with the place of the fault.
std::vector<FrameResult> render_standalone(const RenderOptions& options);

}  // namespace tessera::render
