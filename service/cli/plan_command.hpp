// `tessera plan CONFIG [--frame N] [--window WxH] [--json]`: plans one frame
// of a config file and prints it.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "tessera/core/pixel_viewport.hpp"

namespace tessera::cli {

struct PlanOptions {
    std::string config;
    std::uint64_t frame = 0;
    std::optional<core::PixelViewport> window;
    bool json = false;
};

// "1280x1024" → {0, 0, 1280, 1024}; nothing for anything else.
std::optional<core::PixelViewport> parse_window_size(const std::string& text);

// Prints the plan to `out`, or the error (file:line:col: message) to `err`.
// Returns the process exit code.
int run_plan(const PlanOptions& options, std::ostream& out, std::ostream& err);

}  // namespace tessera::cli
