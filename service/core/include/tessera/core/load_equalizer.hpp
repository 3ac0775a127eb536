// The load equalizer: from the measured draw times of a compound's children
// in the last frame, the next split of the compound among them, so that every
// child is predicted to take the same time. The cost of drawing is modelled
// as a density over the split (the viewport for 2D, HORIZONTAL, VERTICAL; the
// data range for DB), constant over each child's last share: its time over
// its size. New boundaries cut that density into equal parts, and damping
// holds part of the way back at the old boundaries.
//
// The children's tiles keep initial_split's layout, a binary tree whose every
// node halves its children and its area: for 2D alternately along x and y
// (Equalizer's k-d split), so that tiles stay near square and draw less
// geometry twice across their edges than N stripes would, and the first
// measured frame's shares are already the layout; VERTICAL and HORIZONTAL
// make stripes, DB consecutive ranges, in child order. Every node's boundary
// is balanced on its own: the two halves get time in proportion to their
// children.
#pragma once

#include <cstddef>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"
#include "tessera/core/pixel_viewport.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {

// Equalizer's default damping: half way from the old split to the prediction.
inline constexpr double default_damping = .5;

// The narrowest DB range a child is given: a child keeps a share it can
// measure, and 1e4 children of one compound are far more than any config
// names.
inline constexpr double minimum_range = 1e-4;

// One child's measurement in one frame: the share it drew (the viewport or the
// range of the split the frame was planned with, which with config latency is
// not the current one) and how long its draw took, in any unit common to all.
struct LoadSample {
    Viewport viewport;  // 2D, HORIZONTAL, VERTICAL
    Range range;        // DB
    double time = 0;
};

struct LoadEqualizerSettings {
    Equalizer::Mode mode = Equalizer::Mode::two_d;
    // The weight of the old split, as in Equalizer's `damping`: 0 jumps to
    // the prediction, 0.9 moves a tenth of the way (heavily damped), and 1
    // switches damping off as Equalizer's own load equalizer does.
    double damping = default_damping;
    // The compound's size in pixels (x, y ignored); 2D, HORIZONTAL and
    // VERTICAL boundaries land on its whole pixels.
    PixelViewport destination;
    // The smallest tile, in pixels, any child gets (2D, HORIZONTAL, VERTICAL).
    int minimum_width = 1;
    int minimum_height = 1;
    // Each child's usage of its pipe (a view equalizer's, in (0 1]), child
    // by child: the children's times are balanced in proportion to it.
    // Empty: every child's pipe is its own.
    std::vector<double> usage;
};

struct LoadEqualizerResult {
    EqualizerSplit split;
    // Why the frame's samples were not used, when they were not; the split is
    // then the current one. Empty when the samples were used.
    std::string ignored;
};

// The next split of a compound's children after `current`, from one frame's
// samples, one per child in child order, and optionally the samples of the
// frame before (`previous`, empty when there is none): where a boundary was
// measured at two places, the secant through the two measurements finds the
// balance of a cost that the model's evenly spread shares misjudge, as a peak
// near one edge of a share.
//
// Samples are measurements and may be wrong: the frame is ignored as a whole
// (the split stays, `ignored` says why) when a child has no sample, a time is
// negative, NaN or infinite, every time is zero, or the shares drawn do not
// tile the compound. A `previous` unusable by the same rules is left out and
// the step is the one-frame step. A zero time is a measurement (nothing to
// draw there); it counts as a thousandth of the frame's mean time so that the
// density is positive everywhere and the new boundaries are unique.
//
// Throws std::invalid_argument for what is not a measurement: a damping
// outside [0, 1], a current split that does not tile the compound in the
// mode's layout (initial_split's), or a destination too small to give every
// child its minimum tile.
LoadEqualizerResult equalize_load(const EqualizerSplit& current,
                                  std::span<const LoadSample> samples,
                                  const LoadEqualizerSettings& settings,
                                  std::span<const LoadSample> previous = {});

// The settings a config's `load_equalizer` block gives, for a compound of
// `destination` pixels.
LoadEqualizerSettings load_equalizer_settings(const Equalizer& equalizer,
                                              const PixelViewport& destination);

// The measured time of one task of a FramePlan, by its place in the plan.
struct TaskTime {
    std::size_t channel = 0;  // index into FramePlan::channels
    std::size_t task = 0;     // index into ChannelPlan::tasks
    double time = 0;
};

// Per compound path, the samples of the last frame that was measured, for the
// next frame's secant.
using LoadHistory = std::map<std::string, std::vector<LoadSample>>;

struct EqualizedSplits {
    std::map<std::string, EqualizerSplit> splits;
    LoadHistory history;
    // One line per load equalizer whose frame was not used: its compound's
    // path and why.
    std::vector<std::string> ignored;
};

// One step of the frame loop (plan, run, measure, equalize, plan): the splits
// for the next PlanRequest of `config`, from the plan of the frame measured,
// the times of its draw tasks and the splits that plan was made with. Every
// compound with a load equalizer gets an entry; other entries are kept. A
// child's share is read off the plan (the hull of its subtree's draw tasks,
// in the destination or the data range), its time is that of its busiest
// channel (the sum of that channel's draw tasks in the child's subtree, since
// channels draw in parallel), and the compound's pixel size is the hull of its
// children's. A compound whose children did not all draw or were not all
// timed keeps its split, and so does one none of whose children drew (not
// active in this frame) without an `ignored` line, and with its history. `history` is the previous
// step's, empty at first. `usage` is the one the plan was made with (PlanRequest::usage): the
// children it takes out are not in the split, the others' times are balanced by their usage, and
// a split made for other children starts from the even one. Throws std::invalid_argument for a
// time naming a task the plan does not have or a task timed twice.
EqualizedSplits equalize_splits(const Config& config, const FramePlan& plan,
                                std::span<const TaskTime> times,
                                const std::map<std::string, EqualizerSplit>& splits,
                                const LoadHistory& history = {},
                                const std::map<std::string, double>& usage = {});

}  // namespace tessera::core
