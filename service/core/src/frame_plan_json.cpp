#include "tessera/core/frame_plan_json.hpp"

#include <nlohmann/json.hpp>

namespace tessera::core {

namespace {

using Json = nlohmann::ordered_json;

Json pixels(const PixelViewport& pv) { return Json::array({pv.x, pv.y, pv.w, pv.h}); }

Json buffers(BufferMask mask) {
    Json names = Json::array();
    if (mask.has(Buffer::color)) names.push_back("color");
    if (mask.has(Buffer::depth)) names.push_back("depth");
    return names;
}

Json eyes(EyeMask mask) {
    Json names = Json::array();
    for (const Eye eye : {Eye::cyclop, Eye::left, Eye::right}) {
        if (mask.has(eye)) names.push_back(eye_name(eye));
    }
    return names;
}

Json task_json(const PlanTask& task) {
    Json inputs = Json::array();
    for (const FrameInput& input : task.input_frames) {
        inputs.push_back({{"name", input.name},
                          {"from", input.from_channel},
                          {"op", op_name(input.op)},
                          {"order", input.order},
                          {"pixel_viewport", pixels(input.pixel_viewport)},
                          {"destination_viewport", pixels(input.destination_viewport)},
                          {"color_format", to_string(input.color_format)}});
    }
    const PlanFrustum& f = task.frustum;
    Json json = {{"task", task_name(task.kind)},
                 {"compound", task.compound},
                 {"destination", task.destination},
                 {"pixel_viewport", pixels(task.pixel_viewport)},
                 {"destination_viewport", pixels(task.destination_viewport)},
                 {"frustum", Json::array({f.left, f.right, f.bottom, f.top, f.near, f.far})},
                 {"view_matrix", task.view_matrix},
                 {"range", Json::array({task.range.start, task.range.end})},
                 {"eye", eye_name(task.eye)},
                 {"buffers", buffers(task.buffers)},
                 {"output_frame", task.output_frame},
                 {"input_frames", std::move(inputs)}};
    if (task.kind == TaskKind::readback) json["color_format"] = to_string(task.color_format);
    return json;
}

// The channels a mask lets through: ["red"], ["green", "blue"].
Json mask(const ColorMask& m) {
    Json out = Json::array();
    if (m.red) out.push_back("red");
    if (m.green) out.push_back("green");
    if (m.blue) out.push_back("blue");
    return out;
}

}  // namespace

const char* task_name(TaskKind kind) {
    switch (kind) {
        case TaskKind::clear:
            return "clear";
        case TaskKind::draw:
            return "draw";
        case TaskKind::readback:
            return "readback";
        case TaskKind::assemble:
            return "assemble";
    }
    return "unknown";
}

const char* op_name(CompositeOp op) {
    switch (op) {
        case CompositeOp::tile:
            return "tile";
        case CompositeOp::depth:
            return "depth";
        case CompositeOp::alpha:
            return "alpha";
    }
    return "unknown";
}

const char* eye_name(Eye eye) {
    switch (eye) {
        case Eye::cyclop:
            return "cyclop";
        case Eye::left:
            return "left";
        case Eye::right:
            return "right";
    }
    return "unknown";
}

std::string frame_plan_json(const FramePlan& plan, int indent) {
    Json destinations = Json::array();
    for (const Destination& destination : plan.destinations) {
        Json d = {{"channel", destination.channel},
                  {"size", Json::array({destination.size.w, destination.size.h})},
                  {"pixel_viewport", pixels(destination.pixel_viewport)},
                  {"eyes", eyes(destination.eyes)}};
        if (destination.anaglyph) {
            d["anaglyph"] = {{"left_mask", mask(destination.anaglyph->left)},
                             {"right_mask", mask(destination.anaglyph->right)}};
        }
        destinations.push_back(std::move(d));
    }
    Json channels = Json::array();
    for (const ChannelPlan& channel : plan.channels) {
        Json tasks = Json::array();
        for (const PlanTask& task : channel.tasks) tasks.push_back(task_json(task));
        channels.push_back(
            {{"channel", channel.channel},
             {"node", channel.node},
             {"pipe", channel.pipe},
             {"window", channel.window},
             {"window_size", Json::array({channel.window_size.w, channel.window_size.h})},
             {"planes_color", to_string(channel.planes_color)},
             {"tasks", std::move(tasks)}});
    }
    const Json json = {{"frame", plan.frame},
                       {"interactive", plan.interactive},
                       {"destinations", std::move(destinations)},
                       {"channels", std::move(channels)},
                       {"swap_barriers", plan.swap_barriers}};
    return json.dump(indent);
}

}  // namespace tessera::core
