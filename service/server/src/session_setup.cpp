#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "tessera/composite/codec.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/robustness.hpp"
#include "tessera/core/validate.hpp"
#include "tessera/render/compound_check.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/server/field_error.hpp"
#include "tessera/server/session.hpp"

namespace tessera::server {
namespace {

// Equalizer's default config latency: one frame may be under way while
// the next is planned.
constexpr std::uint32_t default_latency = 1;

// Each knob zero (full quality) or within its bounds; the defaults of
// the planner's side filled into `setup`.
void check_interactive(const v1::InteractiveQuality& q, SessionSetup& setup) {
    auto within = [](double value, double low, double high, const char* field) {
        if (value != 0 && !(value >= low && value <= high)) {
            throw FieldError(fmt::format("interactive.{} {}: expected 0 (full quality) or {} to {}",
                                         field, value, low, high),
                             std::string("interactive.") + field);
        }
    };
    within(q.resolution_scale(), 0.1, 1, "resolution_scale");
    within(q.lod(), 0.001, 1, "lod");
    within(q.sample_distance_scale(), 1, 16, "sample_distance_scale");
    if (q.still_after_ms() > 10000) {
        throw FieldError(fmt::format("interactive.still_after_ms {}: expected at most 10000",
                                     q.still_after_ms()),
                         "interactive.still_after_ms");
    }
    if (q.resolution_scale() > 0) setup.resolution_scale = q.resolution_scale();
    if (q.still_after_ms() > 0) setup.rest = std::chrono::milliseconds(q.still_after_ms());
}

}  // namespace

SessionSetup make_setup(const v1::OpenSession& request, std::uint32_t max_window_side,
                        std::uint32_t max_latency) {
    SessionSetup setup;
    setup.request = request;
    const std::string config_name =
        request.config_name().empty() ? "config" : request.config_name();
    setup.config = core::parse_config(request.config_text(), config_name);
    core::validate(setup.config);
    if (setup.config.configs.empty()) throw std::invalid_argument(config_name + ": no config");
    const std::string scene_name = request.scene_name().empty() ? "scene" : request.scene_name();
    const render::Scene scene =
        render::parse_scene(request.scene_json(), scene_name, request.scene_directory());
    setup.camera = request.camera_preset().empty() ? scene.cameras.front().camera
                                                   : scene.camera(request.camera_preset());
    for (const auto& codec : {request.color_codec(), request.depth_codec()}) {
        if (!codec.empty()) (void)composite::parse_codec_spec(codec);
    }
    for (const auto& [name, value] :
         {std::pair{"width", request.width()}, std::pair{"height", request.height()}}) {
        if (value > max_window_side) {
            throw std::invalid_argument(std::string(name) + " " + std::to_string(value) +
                                        ": expected at most " + std::to_string(max_window_side));
        }
    }
    if ((request.width() == 0) != (request.height() == 0)) {
        throw std::invalid_argument("width " + std::to_string(request.width()) + " and height " +
                                    std::to_string(request.height()) +
                                    ": expected both set or neither");
    }
    const auto& config = setup.config.configs.front();
    setup.latency = request.has_latency()
                        ? request.latency()
                        : static_cast<std::uint32_t>(config.latency.value_or(default_latency));
    // Each frame in flight holds its buffers on every render client.
    if (setup.latency > max_latency) {
        throw FieldError(fmt::format("latency {}: expected at most {}", setup.latency, max_latency),
                         "latency");
    }
    if (request.has_interactive()) check_interactive(request.interactive(), setup);
    if (!v1::LostAgentPolicy_IsValid(request.on_lost_agent())) {
        throw FieldError(fmt::format("on_lost_agent {}: expected replace, degrade or fail",
                                     int(request.on_lost_agent())),
                         "on_lost_agent");
    }
    // The request's policy, else the config's robustness, Equalizer's
    // word for the same thing.
    const auto robust = core::robustness(config);
    if (request.on_lost_agent() == v1::LOST_AGENT_POLICY_UNSPECIFIED) {
        setup.request.set_on_lost_agent(robust == core::Robustness::off
                                            ? v1::LOST_AGENT_POLICY_FAIL
                                            : v1::LOST_AGENT_POLICY_REPLACE);
    }
    // Planned once here so that a config the planner refuses is refused now.
    core::PlanRequest plan;
    render::plan_for(scene, plan);
    setup.destination_depth = plan.destination_depth;
    plan.camera = setup.camera;
    if (request.width() > 0) {
        plan.window = core::PixelViewport{0, 0, int(request.width()), int(request.height())};
    }
    const core::FramePlan planned = core::plan_frame(setup.config, plan);
    if (setup.resolution_scale < 1) {
        plan.resolution_scale = setup.resolution_scale;
        (void)core::plan_frame(setup.config, plan);
    }
    try {
        render::check_compounds(scene, planned);
    } catch (const std::invalid_argument& e) {
        throw FieldError(e.what(), "config");
    }
    // The config's own window sizes bound the agents' memory as the
    // request's do; the largest is what one message of the session's
    // frame parts may hold.
    std::uint64_t largest = 0;
    for (const auto& channel : planned.channels) {
        const auto& size = channel.window_size;
        if (std::uint32_t(size.w) > max_window_side || std::uint32_t(size.h) > max_window_side) {
            throw FieldError(fmt::format("channel '{}': window {}x{} pixels, expected at most {} "
                                         "per side",
                                         channel.channel, size.w, size.h, max_window_side),
                             "config");
        }
        largest = std::max(largest, std::uint64_t(size.w) * std::uint64_t(size.h));
    }
    // Float RGBA color and 32-bit depth at worst, uncompressed, and the
    // header: 20 bytes a pixel.
    setup.max_part_bytes = largest * 20 + (64 << 10);
    return setup;
}

}  // namespace tessera::server
