// Equalizer's view equalizer: the pipes of a compound whose children are
// views (or segments of one) shared among them by load. Each child view
// measures its load; the pipes go to the views in proportion, each view
// first using its own pipe (the one its destination channel is on), then
// the pipes it used last frame, then new ones. What a view gets of a pipe
// is the usage of its leaf compound on that pipe: 0 takes the leaf out of
// the frame, anything else weights it in the view's load equalizer.
// Equalizer's law, including its model of a view's load: the time of its
// leaves per leaf, times the square root of their number, for the
// diminishing return of splitting a view further.
#pragma once

#include <map>
#include <span>
#include <string>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"
#include "tessera/core/load_equalizer.hpp"

namespace tessera::core {

// Equalizer's least usage of a pipe a view takes: less is not worth the
// pipe's fixed cost per task.
inline constexpr double minimum_usage = .1;

// A compound with a view equalizer: its compound_path() and, child (view)
// by child, the paths of the leaf compounds below it, in config order.
struct ViewCompound {
    std::string path;
    std::vector<std::vector<std::string>> leaves;
};

// Every compound of `config` with a view equalizer, in config order.
std::vector<ViewCompound> view_compounds(const Config& config);

class ViewEqualizer {
public:
    explicit ViewEqualizer(ViewCompound compound);

    // One measured frame: the time of each of its tasks (every kind; a
    // leaf's clears, draws and readbacks are its load). Leaves learn their
    // pipe from the plan; the usages for the next frame are decided once
    // every leaf's pipe is known and every view drew, on a frame whose draws
    // under the compound all have a time (a draw left out, as one kept from
    // the frame before is, leaves the usage as it was). Throws
    // std::invalid_argument for a time naming a task the plan does not
    // have, or one below zero or not finite.
    void measure(const FramePlan& plan, std::span<const TaskTime> times);

    // Each leaf's usage for the next frame, by path; empty before the
    // first decision, when every leaf is used whole.
    const std::map<std::string, double>& usage() const { return usage_; }

    const ViewCompound& compound() const { return compound_; }

private:
    ViewCompound compound_;
    std::map<std::string, std::string> pipe_of_;  // leaf path -> "node/pipe"
    std::map<std::string, double> usage_;
};

// One view equalizer for each compound of `config` that has one.
std::vector<ViewEqualizer> view_equalizers(const Config& config);

// The usages of all of them, for PlanRequest::usage.
std::map<std::string, double> usage_of(std::span<const ViewEqualizer> equalizers);

}  // namespace tessera::core
