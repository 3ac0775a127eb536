#include "plan_command.hpp"

#include <spdlog/spdlog.h>

#include <charconv>
#include <fstream>
#include <ostream>
#include <sstream>

#include "tessera/core/config_error.hpp"
#include "tessera/core/frame_plan_json.hpp"
#include "tessera/core/frame_plan_text.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/validate.hpp"

namespace tessera::cli {

namespace {

std::optional<int> parse_positive(std::string_view text) {
    int value = 0;
    const auto [last, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || last != text.data() + text.size() || value <= 0)
        return std::nullopt;
    return value;
}

}  // namespace

std::optional<core::PixelViewport> parse_window_size(const std::string& text) {
    const auto x = text.find('x');
    if (x == std::string::npos) return std::nullopt;
    const auto w = parse_positive(std::string_view(text).substr(0, x));
    const auto h = parse_positive(std::string_view(text).substr(x + 1));
    if (!w || !h) return std::nullopt;
    return core::PixelViewport{0, 0, *w, *h};
}

int run_plan(const PlanOptions& options, std::ostream& out, std::ostream& err) {
    std::ifstream file(options.config, std::ios::binary);
    if (!file) {
        err << options.config << ": cannot open the config file\n";
        return 1;
    }
    std::stringstream text;
    text << file.rdbuf();
    try {
        const core::ConfigFile config = core::parse_config(text.str(), options.config);
        core::validate(config);
        core::PlanRequest request;
        request.frame = options.frame;
        request.window = options.window;
        spdlog::debug("planning frame {} of {}", options.frame, options.config);
        const core::FramePlan plan = core::plan_frame(config, request);
        std::size_t tasks = 0;
        for (const auto& channel : plan.channels) tasks += channel.tasks.size();
        spdlog::info("{}: {} destinations, {} channels, {} tasks", options.config,
                     plan.destinations.size(), plan.channels.size(), tasks);
        out << (options.json ? core::frame_plan_json(plan, 2) + "\n" : core::frame_plan_text(plan));
        return 0;
    } catch (const core::ConfigError& error) {
        err << error.what() << '\n';
    } catch (const std::exception& error) {
        err << options.config << ": " << error.what() << '\n';
    }
    return 1;
}

}  // namespace tessera::cli
