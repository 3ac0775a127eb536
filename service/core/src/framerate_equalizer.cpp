#include "tessera/core/framerate_equalizer.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "task_times.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {

namespace {

// Equalizer's bound on the frames it averages.
constexpr std::size_t most_samples = 100;

void collect(const Compound& compound, const std::string& path, int inherited,
             std::vector<FramerateCompound>& out) {
    const int period = compound.period.value_or(inherited);
    const bool equalized =
        std::any_of(compound.equalizers.begin(), compound.equalizers.end(),
                    [](const Equalizer& e) { return e.kind == Equalizer::Kind::framerate; });
    if (equalized) {
        FramerateCompound found{path, {}};
        for (std::size_t i = 0; i < compound.children.size(); ++i) {
            const Compound& child = compound.children[i];
            found.children.push_back(
                {path + "/" + std::to_string(i), child.period.value_or(period)});
        }
        out.push_back(std::move(found));
    }
    for (std::size_t i = 0; i < compound.children.size(); ++i) {
        collect(compound.children[i], path + "/" + std::to_string(i), period, out);
    }
}

}  // namespace

std::vector<FramerateCompound> framerate_compounds(const Config& config) {
    std::vector<FramerateCompound> out;
    for (std::size_t i = 0; i < config.compounds.size(); ++i) {
        collect(config.compounds[i], std::to_string(i), 1, out);
    }
    return out;
}

std::vector<FramerateEqualizer> framerate_equalizers(const Config& config) {
    std::vector<FramerateEqualizer> out;
    for (auto& compound : framerate_compounds(config)) out.emplace_back(std::move(compound));
    return out;
}

FramerateEqualizer::FramerateEqualizer(FramerateCompound compound)
    : compound_(std::move(compound)), samples_(1) {
    for (const auto& child : compound_.children) {
        samples_ = std::max(samples_, std::size_t(std::max(child.period, 1)));
    }
    samples_ = std::min(samples_, most_samples);
}

void FramerateEqualizer::measure(const FramePlan& plan, std::span<const TaskTime> times) {
    // Per child and channel, the seconds of its tasks.
    std::map<std::pair<std::size_t, std::size_t>, double> busy;
    detail::check_task_times(plan, times, "framerate equalizer");
    for (const TaskTime& time : times) {
        const std::string& path = plan.channels[time.channel].tasks[time.task].compound;
        for (std::size_t c = 0; c < compound_.children.size(); ++c) {
            if (compound_within(path, compound_.children[c].path))
                busy[{c, time.channel}] += time.time;
        }
    }
    if (busy.empty()) return;
    double slowest = 0;
    for (const auto& [key, seconds] : busy) {
        slowest = std::max(slowest, seconds / double(compound_.children[key.first].period));
    }
    // Frames finish out of order under DPlex; a sample older than all
    // those kept is no news.
    if (times_.size() == samples_ && plan.frame < times_.front().first) return;
    const auto at = std::upper_bound(
        times_.begin(), times_.end(), plan.frame,
        [](std::uint64_t frame, const auto& sample) { return frame < sample.first; });
    times_.insert(at, {plan.frame, slowest});
    while (times_.size() > samples_) times_.pop_front();
}

std::optional<double> FramerateEqualizer::max_rate() const {
    if (times_.empty()) return std::nullopt;
    double sum = 0;
    for (const auto& [frame, seconds] : times_) sum += seconds;
    const double average = sum / double(times_.size());
    if (!(average > 0)) return std::nullopt;
    return 1 / (average * framerate_slowdown);
}

}  // namespace tessera::core
