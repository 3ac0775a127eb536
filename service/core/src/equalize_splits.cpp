// One step of the frame loop: a measured plan's draw times turned into the
// next frame's splits of every load-equalized compound (load_equalizer.hpp).
#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include "tessera/core/initial_splits.hpp"
#include "tessera/core/load_equalizer.hpp"
#include "tessera/core/planner.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {

namespace {

using Mode = Equalizer::Mode;

// Whole pixels of the destination, [x0, x1) x [y0, y1).
struct PixelBox {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// What the plan says about one child of an equalized compound.
struct ChildDraw {
    bool drew = false;
    bool timed = true;
    PixelBox hull{0, 0, 0, 0};
    Range range{1, 0};
    std::map<std::size_t, double> channel_time;
};

struct SplitUpdater {
    const FramePlan& plan;
    const std::map<std::pair<std::size_t, std::size_t>, double>& time_of;
    const LoadHistory& history;
    const std::map<std::string, double>& usage;
    EqualizedSplits& result;

    void equalize(const Compound& compound, const Equalizer& equalizer, const std::string& path) {
        const Mode mode = equalizer.mode.value_or(Mode::two_d);
        // The children the frame was planned with: a view equalizer may
        // have taken some out, and weights the others.
        ChildrenUsed in_frame = children_used(compound, path, usage);
        const std::vector<std::size_t>& used = in_frame.children;
        const std::size_t n = used.size();
        if (n == 0) return;
        auto given = result.splits.find(path);
        const bool fits = given != result.splits.end() && split_size(given->second, mode) == n;
        const EqualizerSplit current = fits ? given->second : initial_split(mode, n);
        result.splits[path] = current;

        std::vector<ChildDraw> children(n);
        for (std::size_t c = 0; c < plan.channels.size(); ++c) {
            const auto& tasks = plan.channels[c].tasks;
            for (std::size_t t = 0; t < tasks.size(); ++t) {
                const PlanTask& task = tasks[t];
                if (task.kind != TaskKind::draw) continue;
                for (std::size_t i = 0; i < n; ++i) {
                    if (!compound_within(task.compound, path + "/" + std::to_string(used[i])))
                        continue;
                    ChildDraw& child = children[i];
                    const PixelViewport& v = task.destination_viewport;
                    const PixelBox box{v.x, v.y, v.x + v.w, v.y + v.h};
                    child.hull = child.drew ? PixelBox{std::min(child.hull.x0, box.x0),
                                                       std::min(child.hull.y0, box.y0),
                                                       std::max(child.hull.x1, box.x1),
                                                       std::max(child.hull.y1, box.y1)}
                                            : box;
                    child.range = {std::min(child.range.start, task.range.start),
                                   std::max(child.range.end, task.range.end)};
                    child.drew = true;
                    const auto time = time_of.find({c, t});
                    if (time == time_of.end()) {
                        child.timed = false;
                    } else {
                        child.channel_time[c] += time->second;
                    }
                }
            }
        }
        // A compound none of whose children drew is not active this frame (a
        // layout not shown, an eye not drawn, a DPlex phase not its own):
        // nothing was measured, and its last measurement stays for its next
        // frame's secant.
        if (std::none_of(children.begin(), children.end(),
                         [](const ChildDraw& child) { return child.drew; })) {
            if (const auto before = history.find(path); before != history.end()) {
                result.history.insert(*before);
            }
            return;
        }
        for (std::size_t i = 0; i < n; ++i) {
            if (!children[i].drew || !children[i].timed) {
                result.ignored.push_back(
                    "compound " + path + ": child " + std::to_string(used[i]) +
                    (children[i].drew ? " has a draw task without a time" : " drew nothing"));
                return;
            }
        }
        PixelBox hull = children[0].hull;
        Range extent = children[0].range;
        for (const ChildDraw& child : children) {
            hull = {std::min(hull.x0, child.hull.x0), std::min(hull.y0, child.hull.y0),
                    std::max(hull.x1, child.hull.x1), std::max(hull.y1, child.hull.y1)};
            extent = {std::min(extent.start, child.range.start),
                      std::max(extent.end, child.range.end)};
        }
        const PixelViewport outer{hull.x0, hull.y0, hull.x1 - hull.x0, hull.y1 - hull.y0};
        std::vector<LoadSample> samples;
        for (const ChildDraw& child : children) {
            LoadSample sample;
            double busiest = 0;
            for (const auto& [channel, time] : child.channel_time)
                busiest = std::max(busiest, time);
            sample.time = busiest;
            if (mode == Mode::db) {
                const double size = extent.end - extent.start;
                sample.range = {(child.range.start - extent.start) / size,
                                (child.range.end - extent.start) / size};
            } else {
                sample.viewport =
                    relative_viewport(outer, PixelViewport{child.hull.x0, child.hull.y0,
                                                           child.hull.x1 - child.hull.x0,
                                                           child.hull.y1 - child.hull.y0});
            }
            samples.push_back(sample);
        }
        // A split made for other children has no secant to go on.
        const auto before = fits ? history.find(path) : history.end();
        LoadEqualizerSettings settings = load_equalizer_settings(equalizer, outer);
        settings.usage = std::move(in_frame.usage);
        LoadEqualizerResult next =
            equalize_load(current, samples, settings,
                          before != history.end() ? std::span<const LoadSample>(before->second)
                                                  : std::span<const LoadSample>());
        if (next.ignored.empty()) {
            result.history[path] = std::move(samples);
        } else {
            result.ignored.push_back("compound " + path + ": " + next.ignored);
        }
        result.splits[path] = std::move(next.split);
    }

    void walk(const Compound& compound, const std::string& path) {
        for (const Equalizer& equalizer : compound.equalizers) {
            if (equalizer.kind == Equalizer::Kind::load && !compound.children.empty()) {
                equalize(compound, equalizer, path);
            }
        }
        for (std::size_t i = 0; i < compound.children.size(); ++i) {
            walk(compound.children[i], path + "/" + std::to_string(i));
        }
    }
};

}  // namespace

EqualizedSplits equalize_splits(const Config& config, const FramePlan& plan,
                                std::span<const TaskTime> times,
                                const std::map<std::string, EqualizerSplit>& splits,
                                const LoadHistory& history,
                                const std::map<std::string, double>& usage) {
    std::map<std::pair<std::size_t, std::size_t>, double> time_of;
    for (const TaskTime& t : times) {
        if (t.channel >= plan.channels.size() || t.task >= plan.channels[t.channel].tasks.size()) {
            throw std::invalid_argument("equalize_splits: time for task " + std::to_string(t.task) +
                                        " of channel " + std::to_string(t.channel) +
                                        "; the plan has no such task");
        }
        if (!time_of.emplace(std::pair{t.channel, t.task}, t.time).second) {
            throw std::invalid_argument("equalize_splits: task " + std::to_string(t.task) +
                                        " of channel " + std::to_string(t.channel) +
                                        " is timed twice");
        }
    }
    EqualizedSplits result{splits, {}, {}};
    SplitUpdater updater{plan, time_of, history, usage, result};
    for (std::size_t i = 0; i < config.compounds.size(); ++i) {
        updater.walk(config.compounds[i], std::to_string(i));
    }
    return result;
}

}  // namespace tessera::core
