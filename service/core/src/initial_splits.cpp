#include "tessera/core/initial_splits.hpp"

#include <set>
#include <stdexcept>
#include <string>
#include <variant>

namespace tessera::core {

namespace {

double fraction(std::size_t i, std::size_t n) {
    return static_cast<double>(i) / static_cast<double>(n);
}

// Equalizer's 2D split: a k-d tree that halves the children and the area
// alternately along x and y, so 2 children get two columns, 4 a 2x2 grid,
// 3 one column beside two tiles.
void split_2d(const Viewport& area, std::size_t first, std::size_t count, bool along_x,
              std::vector<Viewport>& out) {
    if (count == 1) {
        out[first] = area;
        return;
    }
    const std::size_t left = count / 2;
    const double share = fraction(left, count);
    Viewport a = area;
    Viewport b = area;
    if (along_x) {
        a.w = area.w * share;
        b.x = area.x + a.w;
        b.w = area.w - a.w;
    } else {
        a.h = area.h * share;
        b.y = area.y + a.h;
        b.h = area.h - a.h;
    }
    split_2d(a, first, left, !along_x, out);
    split_2d(b, first + left, count - left, !along_x, out);
}

bool is_db(Equalizer::Mode mode) { return mode == Equalizer::Mode::db; }

void check_unit(double start, double size, const std::string& key, const char* what) {
    if (!(start >= 0 && size > 0 && start + size <= 1 + 1e-12)) {
        throw std::invalid_argument("splits[\"" + key + "\"]: " + what +
                                    " outside [0, 1] or empty");
    }
}

void check_split(const EqualizerSplit& split, Equalizer::Mode mode, std::size_t children,
                 const std::string& key) {
    const std::size_t given = split_size(split, mode);
    const std::size_t other = is_db(mode) ? split.viewports.size() : split.ranges.size();
    const char* kind = is_db(mode) ? "ranges" : "viewports";
    if (given != children || other != 0) {
        throw std::invalid_argument(
            "splits[\"" + key + "\"]: expected " + std::to_string(children) + " " + kind +
            ", one per child, got " + std::to_string(split.viewports.size()) + " viewports and " +
            std::to_string(split.ranges.size()) + " ranges");
    }
    for (const Range& range : split.ranges) {
        check_unit(range.start, range.end - range.start, key, "range");
    }
    for (const Viewport& viewport : split.viewports) {
        check_unit(viewport.x, viewport.w, key, "viewport");
        check_unit(viewport.y, viewport.h, key, "viewport");
    }
}

}  // namespace

EqualizerSplit initial_split(Equalizer::Mode mode, std::size_t children) {
    EqualizerSplit split;
    if (children == 0) return split;
    for (std::size_t i = 0; i < children; ++i) {
        const double start = fraction(i, children);
        const double end = fraction(i + 1, children);
        switch (mode) {
            case Equalizer::Mode::db:
                split.ranges.push_back({start, end});
                break;
            case Equalizer::Mode::vertical:
                split.viewports.push_back({start, 0, end - start, 1});
                break;
            case Equalizer::Mode::horizontal:
                split.viewports.push_back({0, start, 1, end - start});
                break;
            case Equalizer::Mode::two_d:
                break;
        }
    }
    if (mode == Equalizer::Mode::two_d) {
        split.viewports.resize(children);
        split_2d(Viewport{}, 0, children, true, split.viewports);
    }
    return split;
}

std::size_t split_size(const EqualizerSplit& split, Equalizer::Mode mode) {
    return mode == Equalizer::Mode::db ? split.ranges.size() : split.viewports.size();
}

ChildrenUsed children_used(const Compound& compound, const std::string& path,
                           const std::map<std::string, double>& usage) {
    ChildrenUsed used;
    for (std::size_t i = 0; i < compound.children.size(); ++i) {
        const auto u = usage.find(path + "/" + std::to_string(i));
        used.governed = used.governed || u != usage.end();
        if (u != usage.end() && u->second == 0) continue;
        used.children.push_back(i);
        used.usage.push_back(u == usage.end() ? 1 : u->second);
    }
    return used;
}

void apply_splits(Compound& compound, std::vector<int>& path,
                  const std::map<std::string, EqualizerSplit>& splits,
                  const std::map<std::string, double>& usage) {
    const std::string key = compound_path(path);
    for (const Equalizer& equalizer : compound.equalizers) {
        if (equalizer.kind != Equalizer::Kind::load && equalizer.kind != Equalizer::Kind::tree) {
            continue;
        }
        const Equalizer::Mode mode = equalizer.mode.value_or(Equalizer::Mode::two_d);
        const ChildrenUsed in_frame = children_used(compound, key, usage);
        const std::vector<std::size_t>& used = in_frame.children;
        if (used.empty()) continue;
        auto given = splits.find(key);
        if (given != splits.end() && in_frame.governed &&
            split_size(given->second, mode) != used.size()) {
            given = splits.end();
        }
        if (given != splits.end()) check_split(given->second, mode, used.size(), key);
        const EqualizerSplit split =
            given != splits.end() ? given->second : initial_split(mode, used.size());
        for (std::size_t j = 0; j < used.size(); ++j) {
            Compound& child = compound.children[used[j]];
            if (is_db(mode)) {
                child.range = split.ranges[j];
            } else {
                child.viewport = split.viewports[j];
            }
        }
    }
    for (std::size_t i = 0; i < compound.children.size(); ++i) {
        path.push_back(static_cast<int>(i));
        apply_splits(compound.children[i], path, splits, usage);
        path.pop_back();
    }
}

namespace {

// The channel a compound draws on where it or a compound above it names
// one (a view/segment destination is resolved by the planner, later):
// what an output frame's default name `frame.<channel>` takes.
std::string channel_of(const Compound& compound, const std::string& inherited) {
    const auto* own = compound.channel ? std::get_if<std::string>(&*compound.channel) : nullptr;
    return own ? *own : compound.channel ? std::string() : inherited;
}

std::string frame_name(const Frame& frame, const std::string& channel) {
    if (!frame.name.empty()) return frame.name;
    return channel.empty() ? std::string() : "frame." + channel;
}

void take_out(Compound& compound, const std::string& path,
              const std::map<std::string, double>& usage, const std::string& inherited,
              std::set<std::string>& gone) {
    const std::string channel = channel_of(compound, inherited);
    if (const auto u = usage.find(path); u != usage.end() && u->second == 0) {
        for (const Frame& frame : compound.output_frames) gone.insert(frame_name(frame, channel));
        compound.tasks = TaskMask();
        compound.output_frames.clear();
        compound.children.clear();
        compound.equalizers.clear();
        return;
    }
    for (std::size_t i = 0; i < compound.children.size(); ++i) {
        take_out(compound.children[i], path + "/" + std::to_string(i), usage, channel, gone);
    }
}

void produced(const Compound& compound, const std::string& inherited,
              std::set<std::string>& names) {
    const std::string channel = channel_of(compound, inherited);
    for (const Frame& frame : compound.output_frames) names.insert(frame_name(frame, channel));
    for (const Compound& child : compound.children) produced(child, channel, names);
}

void drop_inputs(Compound& compound, const std::set<std::string>& gone) {
    std::erase_if(compound.input_frames,
                  [&](const Frame& frame) { return gone.contains(frame.name); });
    for (Compound& child : compound.children) drop_inputs(child, gone);
}

}  // namespace

void apply_usage(Compound& compound, const std::string& path,
                 const std::map<std::string, double>& usage) {
    for (const auto& [key, u] : usage) {
        if (!(u >= 0 && u <= 1)) {
            throw std::invalid_argument("usage[\"" + key + "\"]: " + std::to_string(u) +
                                        ", expected a usage in [0 1]");
        }
    }
    std::set<std::string> gone;
    take_out(compound, path, usage, "", gone);
    gone.erase("");
    if (gone.empty()) return;
    std::set<std::string> still;
    produced(compound, "", still);
    for (const std::string& name : still) gone.erase(name);
    drop_inputs(compound, gone);
}

}  // namespace tessera::core
