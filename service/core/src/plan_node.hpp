// The compound tree as the planner walks it: each compound with what it
// inherits resolved, the pixel arithmetic of its region, and the checks of
// its frames' names, which need the tree and nothing of the planner. For
// planner.cpp and plan_node.cpp.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "channel_index.hpp"
#include "stereo_mode.hpp"
#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"

namespace tessera::core::plan_tree {

// A compound with everything it inherits resolved.
struct Node {
    const Compound* compound = nullptr;
    std::string path;                       // compound_path() in the config
    const ChannelEntry* channel = nullptr;  // null for a group without a channel
    int destination = -1;
    TaskMask tasks;
    BufferMask buffers;
    Viewport viewport;     // within the destination channel
    PixelViewport region;  // the same in pixels of the destination channel
    Range range;
    EyeMask eyes;
    StereoAttributes stereo;
    Wall wall;                     // the wall this compound's frustum comes from …
    PixelViewport wall_region;     // … and the part of the destination it covers
    int shift_x = 0, shift_y = 0;  // region + shift: the pixels in the channel's window
    std::optional<SwapBarrier> swap_barrier;
    std::string barrier_scope;
    // DPlex: the compound draws frame N when N % period == phase (both
    // inherited), and only where its parent draws that frame too; in
    // other frames it has no task and joins no barrier.
    int period = 1;
    int phase = 0;
    bool active = true;
    std::vector<Node> children;
};

// DPlex: the period and phase `node` inherits from `parent` (none: the
// root) unless `compound` sets them, and whether it draws `frame`. Throws
// ConfigError for a period below 1 or a phase outside it.
void inherit_phase(Node& node, const Compound& compound, const Node* parent, std::uint64_t frame);

// The stereo attributes `node` inherits from `parent` (none: the root) and
// those `compound` sets. Throws UnsupportedError for one set below the
// destination compound: one image or two is the destination's to say.
void inherit_stereo(Node& node, const Compound& compound, const Node* parent);

// Where `region` (destination pixels) lies in the node's channel's window.
PixelViewport in_window(const Node& node, const PixelViewport& region);

// The part of the node's region its channel has, in destination pixels.
PixelViewport clipped_region(const Node& node);

// A child on its parent's channel clears what the parent has just cleared
// (2D: the destination's own tile); nothing was drawn in between, so the
// second clear would only cost fill rate: whether `tasks` end in a clear
// that covers `clear`.
bool already_cleared(const std::vector<PlanTask>& tasks, const PlanTask& clear);

// Whether `compound` and every compound below it ask for no task
// (`task [ ]`): a tree that is only there to join a swap barrier.
bool asks_no_task(const Compound& compound);

// A frame's name, or the default Equalizer gives an unnamed one.
std::string frame_name(const Node& node, const Frame& frame);

// Throws ConfigError for an input frame on a compound without a channel,
// or one that no output frame of the tree is named as.
void check_frames(const Node& tree);

}  // namespace tessera::core::plan_tree
