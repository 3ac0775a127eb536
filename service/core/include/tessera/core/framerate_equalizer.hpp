// Equalizer's framerate equalizer: the pace at which a DPlex compound's
// destination shows frames. Its children draw frames in turns, each taking
// `period` frames' time for one of its own; left alone, the frames come out
// in bursts wherever turns happen to end together. Held to the children's
// average time per frame (a child's time over its period), a little slower
// so that a child running late does not break the rhythm, they come out
// evenly, as Equalizer's framerate equalizer holds them.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"
#include "tessera/core/load_equalizer.hpp"

namespace tessera::core {

// A compound with a framerate equalizer: its compound_path() and, child by
// child, the path and the DPlex period each draws in (inherited as the
// planner inherits it; 1 where none is given).
struct FramerateCompound {
    struct Child {
        std::string path;
        int period = 1;
    };
    std::string path;
    std::vector<Child> children;
};

// Every compound of `config` with a framerate equalizer, in config order.
std::vector<FramerateCompound> framerate_compounds(const Config& config);

// How much longer than the measured average a frame is given: Equalizer's
// margin, which keeps one late child from breaking the rhythm.
inline constexpr double framerate_slowdown = 1.05;

class FramerateEqualizer {
public:
    // Averages over as many frames as the longest period among the
    // compound's children (at most 100), Equalizer's choice: one full turn.
    explicit FramerateEqualizer(FramerateCompound compound);

    // One measured frame: the time of each of its tasks (every kind; a
    // channel is busy with all of them). A child's channel's time per frame
    // is its tasks' time under the child over the child's period; the
    // frame's is that of its slowest such channel. A frame in which no child
    // had a task is no sample. Throws std::invalid_argument for a time
    // naming a task the plan does not have, or one below zero or not finite.
    void measure(const FramePlan& plan, std::span<const TaskTime> times);

    // The most frames per second the destination shows: the inverse of the
    // newest frames' average time, times framerate_slowdown. None before a
    // frame is measured, or while the frames take no measurable time.
    std::optional<double> max_rate() const;

    const FramerateCompound& compound() const { return compound_; }

private:
    FramerateCompound compound_;
    std::size_t samples_;
    // The newest samples, newest last: frame number, seconds per frame.
    std::deque<std::pair<std::uint64_t, double>> times_;
};

// One framerate equalizer for each compound of `config` that has one.
std::vector<FramerateEqualizer> framerate_equalizers(const Config& config);

}  // namespace tessera::core
