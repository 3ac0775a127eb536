#include "plan_node.hpp"

#include "tessera/core/config_error.hpp"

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

}  // namespace

std::string frame_name(const Node& node, const Frame& frame) {
    return frame.name.empty() ? "frame." + node.channel->channel : frame.name;
}

void check_frames(const Node& tree) {
    std::set<std::string> outputs;
    collect_names(tree, outputs);
    check_inputs(tree, outputs);
}

}  // namespace tessera::core::plan_tree
