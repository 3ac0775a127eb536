#include "tessera/core/view_equalizer.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>

#include "task_times.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {

namespace {

void collect_leaves(const Compound& compound, const std::string& path,
                    std::vector<std::string>& out) {
    if (compound.children.empty()) {
        out.push_back(path);
        return;
    }
    for (std::size_t i = 0; i < compound.children.size(); ++i) {
        collect_leaves(compound.children[i], path + "/" + std::to_string(i), out);
    }
}

void collect(const Compound& compound, const std::string& path, std::vector<ViewCompound>& out) {
    const bool equalized =
        std::any_of(compound.equalizers.begin(), compound.equalizers.end(),
                    [](const Equalizer& e) { return e.kind == Equalizer::Kind::view; });
    if (equalized) {
        ViewCompound found{path, {}};
        for (std::size_t i = 0; i < compound.children.size(); ++i) {
            found.leaves.emplace_back();
            collect_leaves(compound.children[i], path + "/" + std::to_string(i),
                           found.leaves.back());
        }
        out.push_back(std::move(found));
    }
    for (std::size_t i = 0; i < compound.children.size(); ++i) {
        collect(compound.children[i], path + "/" + std::to_string(i), out);
    }
}

std::string pipe_name(const ChannelPlan& channel) { return channel.node + "/" + channel.pipe; }

// The three steps of Equalizer's assignment, over one frame's state: each
// leaf's usage (last frame's until a step sets it) and how much of each
// pipe the views have taken so far.
class Assignment {
public:
    Assignment(const ViewCompound& compound, const std::map<std::string, std::string>& pipe_of,
               std::map<std::string, double> usage)
        : compound_(compound), pipe_of_(pipe_of), usage_(std::move(usage)) {}

    // A view's own pipe first: its first leaf there gets what the view
    // needs of it, at most the pipe, or what another view left of it.
    void use_own(std::size_t view, const std::string& own, double& resources) {
        for (const std::string& leaf : compound_.leaves[view]) {
            if (pipe_of_.at(leaf) != own) continue;
            if (taken_[own] >= 1) {
                usage_[leaf] = 0;
            } else {
                take(leaf, resources);
            }
            return;
        }
    }

    // Then the other pipes the view used last frame, each whole or not at
    // all, while it needs more than a least usage.
    void use_previous(std::size_t view, const std::string& own, double& resources) {
        for (const std::string& leaf : compound_.leaves[view]) {
            const std::string& pipe = pipe_of_.at(leaf);
            if (usage_[leaf] == 0 || pipe == own) continue;
            usage_[leaf] = 0;
            if (resources <= minimum_usage) continue;
            double& taken = taken_[pipe];
            if (taken > 0) continue;
            double use = std::min(1.0, resources);
            if (use + minimum_usage > 1) use = 1;
            taken = use;
            usage_[leaf] = use;
            resources -= use;
        }
    }

    // Then, where it needs more than a least usage or has no leaf yet,
    // pipes it did not use, what is left of them; a view that got nothing
    // at all draws on its first leaf with what it needs.
    void use_new(std::size_t view, double& resources) {
        bool has_some = uses_any(view);
        if (resources <= minimum_usage && has_some) return;
        for (const std::string& leaf : compound_.leaves[view]) {
            if (usage_[leaf] != 0 || taken_[pipe_of_.at(leaf)] >= 1) continue;
            take(leaf, resources);
            has_some = true;
            if (resources <= minimum_usage) break;
        }
        if (!has_some) usage_[compound_.leaves[view].front()] = std::max(resources, minimum_usage);
    }

    std::map<std::string, double> usage() && { return std::move(usage_); }

private:
    // `leaf` takes what the view needs of its pipe, at most the pipe, or
    // what other views left of it (at least a least usage), which fills it.
    void take(const std::string& leaf, double& resources) {
        double& taken = taken_[pipe_of_.at(leaf)];
        const double use =
            taken > 0 ? std::max(1 - taken, minimum_usage) : std::min(1.0, resources);
        usage_[leaf] = use;
        resources -= use;
        taken = taken > 0 ? 1 : use;
    }

    bool uses_any(std::size_t view) const {
        return std::any_of(compound_.leaves[view].begin(), compound_.leaves[view].end(),
                           [&](const std::string& leaf) { return usage_.at(leaf) > 0; });
    }

    const ViewCompound& compound_;
    const std::map<std::string, std::string>& pipe_of_;
    std::map<std::string, double> usage_;
    std::map<std::string, double> taken_;  // per pipe
};

}  // namespace

std::vector<ViewCompound> view_compounds(const Config& config) {
    std::vector<ViewCompound> out;
    for (std::size_t i = 0; i < config.compounds.size(); ++i) {
        collect(config.compounds[i], std::to_string(i), out);
    }
    return out;
}

ViewEqualizer::ViewEqualizer(ViewCompound compound) : compound_(std::move(compound)) {}

void ViewEqualizer::measure(const FramePlan& plan, std::span<const TaskTime> times) {
    std::map<std::string, double> load;  // per leaf
    std::set<std::pair<std::size_t, std::size_t>> timed;
    detail::check_task_times(plan, times, "view equalizer");
    for (const TaskTime& time : times) {
        timed.insert({time.channel, time.task});
        const ChannelPlan& channel = plan.channels[time.channel];
        const PlanTask& task = channel.tasks[time.task];
        for (std::size_t v = 0; v < compound_.leaves.size(); ++v) {
            for (const std::string& leaf : compound_.leaves[v]) {
                if (!compound_within(task.compound, leaf)) continue;
                pipe_of_[leaf] = pipe_name(channel);
                if (task.kind != TaskKind::assemble) load[leaf] += time.time;
            }
        }
    }
    // A view's own pipe: the one its destination channel is on. A leaf
    // whose draw has no time (drawn as the frame before, not measured)
    // leaves the frame undecided.
    std::vector<std::string> shown_on(plan.destinations.size());  // per destination, its pipe
    for (const ChannelPlan& channel : plan.channels) {
        for (std::size_t d = 0; d < plan.destinations.size(); ++d) {
            if (plan.destinations[d].channel == channel.channel) shown_on[d] = pipe_name(channel);
        }
    }
    bool untimed = false;
    std::vector<bool> active(compound_.leaves.size(), false);
    std::vector<std::string> own_pipe(compound_.leaves.size());
    for (std::size_t c = 0; c < plan.channels.size(); ++c) {
        const ChannelPlan& channel = plan.channels[c];
        for (std::size_t t = 0; t < channel.tasks.size(); ++t) {
            const PlanTask& task = channel.tasks[t];
            if (task.kind == TaskKind::draw && !timed.contains({c, t}) &&
                compound_within(task.compound, compound_.path)) {
                untimed = true;
            }
            for (std::size_t v = 0; v < compound_.leaves.size(); ++v) {
                const std::string view = compound_.path + "/" + std::to_string(v);
                if (!compound_within(task.compound, view)) continue;
                active[v] = true;
                own_pipe[v] = shown_on[std::size_t(task.destination)];
            }
        }
    }
    // Decided over the views of this frame (a view of a layout not shown,
    // or for an eye not drawn, has no task and keeps its usage) and their
    // leaves whose pipe is known (a leaf that never drew has none), on a
    // frame in which each of them drew.
    if (untimed) return;
    ViewCompound views{compound_.path, {}};
    std::vector<std::string> own;
    std::vector<double> view_load;
    std::set<std::string> pipes;
    double total = 0;
    for (std::size_t v = 0; v < compound_.leaves.size(); ++v) {
        if (!active[v]) continue;
        std::vector<std::string> leaves;
        double time = 0;
        std::size_t drawn = 0;
        for (const std::string& leaf : compound_.leaves[v]) {
            if (!pipe_of_.contains(leaf)) continue;
            leaves.push_back(leaf);
            pipes.insert(pipe_of_.at(leaf));
            if (const auto found = load.find(leaf); found != load.end()) {
                time += found->second;
                ++drawn;
            }
        }
        if (leaves.empty()) continue;
        if (drawn == 0) return;
        const double n = double(drawn);
        view_load.push_back(std::max(time / n * std::sqrt(n), 1e-9));
        total += view_load.back();
        views.leaves.push_back(std::move(leaves));
        own.push_back(own_pipe[v]);
    }
    if (views.leaves.empty()) return;
    std::map<std::string, double> previous = usage_;
    for (const auto& leaves : views.leaves) {
        for (const std::string& leaf : leaves) previous.try_emplace(leaf, 1.0);
    }
    const double per_pipe = total / double(pipes.size());
    Assignment assignment(views, pipe_of_, std::move(previous));
    std::vector<double> resources(views.leaves.size());
    for (std::size_t v = 0; v < views.leaves.size(); ++v) {
        resources[v] = view_load[v] / per_pipe;
        assignment.use_own(v, own[v], resources[v]);
    }
    for (std::size_t v = 0; v < views.leaves.size(); ++v) {
        assignment.use_previous(v, own[v], resources[v]);
    }
    for (std::size_t v = 0; v < views.leaves.size(); ++v) assignment.use_new(v, resources[v]);
    usage_ = std::move(assignment).usage();
}

std::vector<ViewEqualizer> view_equalizers(const Config& config) {
    std::vector<ViewEqualizer> out;
    for (auto& compound : view_compounds(config)) out.emplace_back(std::move(compound));
    return out;
}

std::map<std::string, double> usage_of(std::span<const ViewEqualizer> equalizers) {
    std::map<std::string, double> out;
    for (const ViewEqualizer& e : equalizers) out.insert(e.usage().begin(), e.usage().end());
    return out;
}

}  // namespace tessera::core
