#include "plan_node.hpp"

#include <algorithm>
#include <string>

#include "tessera/core/config_error.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core::plan_tree {
namespace {

void collect_names(const Node& node, std::set<std::string>& outputs) {
    if (node.channel) {
        for (const Frame& frame : node.compound->output_frames)
            outputs.insert(frame_name(node, frame));
    }
    for (const Node& child : node.children) collect_names(child, outputs);
}

void check_inputs(const Node& node, const std::set<std::string>& outputs) {
    for (const Frame& frame : node.compound->input_frames) {
        if (!node.channel) {
            throw ConfigError(frame.where, "input frame on a compound without a channel");
        }
        if (!outputs.contains(frame_name(node, frame))) {
            throw ConfigError(frame.where, "input frame \"" + frame_name(node, frame) +
                                               "\" has no output frame of that name");
        }
    }
    for (const Node& child : node.children) check_inputs(child, outputs);
}

PixelViewport clip(const PixelViewport& region, const PixelViewport& channel) {
    const int x0 = std::max(region.x, channel.x);
    const int y0 = std::max(region.y, channel.y);
    const int x1 = std::min(region.x + region.w, channel.x + channel.w);
    const int y1 = std::min(region.y + region.h, channel.y + channel.h);
    return {x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)};
}

bool contains(const PixelViewport& outer, const PixelViewport& inner) {
    return inner.x >= outer.x && inner.y >= outer.y && inner.x + inner.w <= outer.x + outer.w &&
           inner.y + inner.h <= outer.y + outer.h;
}

}  // namespace

void inherit_phase(Node& node, const Compound& compound, const Node* parent, std::uint64_t frame) {
    node.period = compound.period.value_or(parent ? parent->period : 1);
    node.phase = compound.phase.value_or(parent ? parent->phase : 0);
    if (node.period < 1 || node.phase < 0 || node.phase >= node.period) {
        throw ConfigError(compound.where,
                          "period " + std::to_string(node.period) + " phase " +
                              std::to_string(node.phase) +
                              ": expected a period of 1 or more and 0 <= phase < period");
    }
    node.active = (!parent || parent->active) &&
                  frame % std::uint64_t(node.period) == std::uint64_t(node.phase);
}

PixelViewport in_window(const Node& node, const PixelViewport& region) {
    return {region.x + node.shift_x, region.y + node.shift_y, region.w, region.h};
}

PixelViewport clipped_region(const Node& node) {
    const PixelViewport pixels = clip(in_window(node, node.region), node.channel->pixel_viewport);
    return {pixels.x - node.shift_x, pixels.y - node.shift_y, pixels.w, pixels.h};
}

bool already_cleared(const std::vector<PlanTask>& tasks, const PlanTask& clear) {
    for (auto it = tasks.rbegin(); it != tasks.rend() && it->kind == TaskKind::clear; ++it) {
        if (it->eye == clear.eye && (it->buffers & clear.buffers) == clear.buffers &&
            contains(it->pixel_viewport, clear.pixel_viewport)) {
            return true;
        }
    }
    return false;
}

bool asks_no_task(const Compound& compound) {
    if (!compound.tasks || !compound.tasks->empty()) return false;
    return std::all_of(compound.children.begin(), compound.children.end(), asks_no_task);
}

std::string frame_name(const Node& node, const Frame& frame) {
    return frame.name.empty() ? "frame." + node.channel->channel : frame.name;
}

void check_frames(const Node& tree) {
    std::set<std::string> outputs;
    collect_names(tree, outputs);
    check_inputs(tree, outputs);
}

void inherit_stereo(Node& node, const Compound& compound, const Node* parent) {
    if (parent && parent->channel && sets_stereo(compound)) {
        throw UnsupportedError(compound.where, "stereo attribute below the destination compound");
    }
    node.stereo =
        inherit(parent ? parent->stereo : StereoAttributes{}, stereo_attributes(compound));
}

}  // namespace tessera::core::plan_tree

namespace tessera::core {

std::string compound_path(std::span<const int> indices) {
    std::string path;
    for (const int index : indices) {
        if (!path.empty()) path += '/';
        path += std::to_string(index);
    }
    return path;
}

bool compound_within(const std::string& path, const std::string& root) {
    return path.size() >= root.size() && path.compare(0, root.size(), root) == 0 &&
           (path.size() == root.size() || path[root.size()] == '/');
}

}  // namespace tessera::core
