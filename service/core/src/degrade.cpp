#include "tessera/core/degrade.hpp"

#include <algorithm>
#include <map>
#include <optional>
#include <variant>

#include "destination.hpp"
#include "number_text.hpp"
#include "tessera/core/default_name.hpp"
#include "tessera/core/initial_splits.hpp"

namespace tessera::core {

namespace {

// What must match for a compound to move from one channel to another and
// keep its frame's size: the window's size (pixels or a share of the
// screen) and the channel's within it.
struct Shape {
    std::optional<WindowViewport> window;
    std::optional<Viewport> channel;
    std::optional<PixelViewport> channel_pixels;
    static Shape of(const Window& window, const Channel& channel) {
        Shape shape{window.viewport, channel.viewport, channel.pixel_viewport};
        // Only sizes count: windows and channels may lie anywhere.
        if (shape.window) {
            std::visit([](auto& v) { v.x = v.y = 0; }, *shape.window);
        }
        if (shape.channel) shape.channel->x = shape.channel->y = 0;
        if (shape.channel_pixels) shape.channel_pixels->x = shape.channel_pixels->y = 0;
        return shape;
    }
    friend bool operator==(const Shape&, const Shape&) = default;
};

struct ChannelHome {
    std::string node;
    Shape shape;
};

std::string join(const std::vector<int>& path) {
    std::string text;
    for (int i : path) text += (text.empty() ? "" : ".") + std::to_string(i);
    return text;
}

std::string describe(const Compound& compound, const std::vector<int>& path) {
    const std::string at = "compound " + join(path);
    return compound.name.empty() ? at : at + " \"" + compound.name + "\"";
}

std::string describe(const Range& r) {
    return "[" + detail::number_text(r.start) + " " + detail::number_text(r.end) + "]";
}

std::string describe(const Viewport& v) { return detail::number_text(v); }

bool has_share_equalizer(const Compound& compound) {
    return std::any_of(compound.equalizers.begin(), compound.equalizers.end(), [](const auto& e) {
        return e.kind == Equalizer::Kind::load || e.kind == Equalizer::Kind::tree;
    });
}

class Pruner {
public:
    Pruner(Config& config, const std::set<std::string>& lost) : config_(config) {
        std::size_t channel_index = 0;
        for (std::size_t n = 0; n < config.nodes.size(); ++n) {
            Node& node = config.nodes[n];
            node.name = default_name(node.name, "node", n);
            for (Pipe& pipe : node.pipes) {
                for (Window& window : pipe.windows) {
                    for (Channel& channel : window.channels) {
                        // Unnamed channels are named by their index over
                        // the whole config, which the lost nodes shift.
                        channel.name = default_name(channel.name, "channel", channel_index++);
                        homes_[channel.name] = {node.name, Shape::of(window, channel)};
                        channel_names_.push_back(channel.name);
                    }
                }
            }
        }
        std::set<std::string> unknown = lost;
        for (const Node& node : config.nodes) unknown.erase(node.name);
        if (!unknown.empty()) {
            throw std::invalid_argument("degrade: no node \"" + *unknown.begin() +
                                        "\" in the config");
        }
        lost_nodes_ = lost;
        for (Canvas& canvas : config.canvases) {
            for (Segment& segment : canvas.segments) {
                if (const auto* index =
                        segment.channel ? std::get_if<int>(&*segment.channel) : nullptr;
                    index && *index >= 0 && *index < int(channel_names_.size())) {
                    segment.channel = channel_names_[std::size_t(*index)];
                }
            }
        }
    }

    std::vector<std::string> run() {
        std::vector<Compound> roots;
        for (std::size_t r = 0; r < config_.compounds.size(); ++r) {
            Compound& root = config_.compounds[r];
            const std::vector<int> path{int(r)};
            name_frames(root, destination(root));
            if (!prune(root, destination(root), path)) {
                throw DegradeRefused(describe(root, path) + ": its destination channel \"" +
                                     destination(root) + "\" is on lost node " +
                                     node_of(destination(root)) +
                                     " and no child of it is left to take its place");
            }
        }
        drop_inputs(config_.compounds);
        std::erase_if(config_.nodes, [&](const Node& n) { return lost_nodes_.contains(n.name); });
        if (config_.nodes.empty()) throw DegradeRefused("every node of the config is lost");
        for (const Canvas& canvas : config_.canvases) {
            for (const Segment& segment : canvas.segments) {
                const auto* name =
                    segment.channel ? std::get_if<std::string>(&*segment.channel) : nullptr;
                if (name && lost(*name)) {
                    throw DegradeRefused("segment \"" + segment.name + "\" of canvas \"" +
                                         canvas.name + "\" shows channel \"" + *name +
                                         "\" of lost node " + node_of(*name) +
                                         ": its picture would be lost");
                }
            }
        }
        return std::move(changes_);
    }

private:
    bool lost(const std::string& channel) const {
        const auto home = homes_.find(channel);
        return home != homes_.end() && lost_nodes_.contains(home->second.node);
    }
    std::string node_of(const std::string& channel) const {
        const auto home = homes_.find(channel);
        return home == homes_.end() ? "?" : home->second.node;
    }

    // The lost nodes a compound's draws were on.
    std::string lost_under(const Compound& compound, const std::string& inherited) const {
        std::set<std::string> nodes;
        collect_lost(compound, inherited, nodes);
        std::string text;
        for (const auto& n : nodes) text += (text.empty() ? "" : ", ") + n;
        return text;
    }
    void collect_lost(const Compound& compound, const std::string& inherited,
                      std::set<std::string>& nodes) const {
        const std::string channel = effective(compound, inherited);
        if (compound.children.empty() && lost(channel)) nodes.insert(node_of(channel));
        for (const Compound& child : compound.children) collect_lost(child, channel, nodes);
    }

    // A root's channel: its own, or its view/segment's.
    Segment* segment_of(const Compound& root) {
        const auto* ref = root.channel ? std::get_if<ViewSegmentRef>(&*root.channel) : nullptr;
        if (!ref) return nullptr;
        const DestinationKey key = destination_key(config_, *ref, root.channel_where);
        return &config_.canvases[key.canvas].segments[key.segment];
    }
    std::string destination(const Compound& root) {
        if (const Segment* segment = segment_of(root)) {
            const auto* name =
                segment->channel ? std::get_if<std::string>(&*segment->channel) : nullptr;
            return name ? *name : std::string();
        }
        return effective(root, {});
    }
    static std::string effective(const Compound& compound, const std::string& inherited) {
        const auto* name =
            compound.channel ? std::get_if<std::string>(&*compound.channel) : nullptr;
        return name ? *name : inherited;
    }

    // Default frame names follow the compound's channel, which may move.
    static void name_frames(Compound& compound, const std::string& inherited) {
        const std::string channel = effective(compound, inherited);
        for (auto* frames : {&compound.input_frames, &compound.output_frames}) {
            for (Frame& frame : *frames) {
                if (frame.name.empty()) frame.name = "frame." + channel;
            }
        }
        for (Compound& child : compound.children) name_frames(child, channel);
    }

    static void collect_frames(const Compound& compound, std::set<std::string>& inputs,
                               std::set<std::string>& outputs) {
        for (const Frame& f : compound.input_frames) inputs.insert(f.name);
        for (const Frame& f : compound.output_frames) outputs.insert(f.name);
        for (const Compound& child : compound.children) collect_frames(child, inputs, outputs);
    }

    // Whether `compound` stays; children that do not are taken out and
    // their shares given to those left.
    bool prune(Compound& compound, const std::string& inherited, const std::vector<int>& path) {
        const std::string channel = path.size() == 1 ? inherited : effective(compound, inherited);
        if (compound.children.empty()) return !lost(channel);
        std::vector<std::pair<Compound, std::vector<int>>> gone;
        std::vector<bool> keep(compound.children.size());
        for (std::size_t i = 0; i < compound.children.size(); ++i) {
            std::vector<int> child_path = path;
            child_path.push_back(int(i));
            keep[i] = prune(compound.children[i], channel, child_path);
        }
        if (std::none_of(keep.begin(), keep.end(), [](bool k) { return k; })) return false;
        std::vector<Compound> kept;
        for (std::size_t i = 0; i < compound.children.size(); ++i) {
            if (keep[i]) {
                kept.push_back(std::move(compound.children[i]));
            } else {
                std::vector<int> child_path = path;
                child_path.push_back(int(i));
                // A subtree is checked where it goes as a whole.
                forget(compound.children[i], child_path, channel);
                gone.emplace_back(std::move(compound.children[i]), std::move(child_path));
            }
        }
        compound.children = std::move(kept);
        if (!gone.empty()) share_out(compound, gone, path);
        if (lost(channel)) move(compound, channel, path);
        return true;
    }

    // A lost subtree's frames: those it sent go from every input that
    // names them; one that took in frames from outside itself composited
    // them, and what it composited would be lost.
    void forget(const Compound& child, const std::vector<int>& path, const std::string& channel) {
        std::set<std::string> inputs;
        std::set<std::string> outputs;
        collect_frames(child, inputs, outputs);
        for (const std::string& input : inputs) {
            if (!outputs.contains(input)) {
                throw DegradeRefused(describe(child, path) + " on lost node " +
                                     lost_under(child, channel) + " composited frame \"" + input +
                                     "\" of another compound: that part of the picture would "
                                     "be lost");
            }
        }
        dropped_frames_.insert(outputs.begin(), outputs.end());
    }

    void share_out(Compound& compound,
                   const std::vector<std::pair<Compound, std::vector<int>>>& gone,
                   const std::vector<int>& path) {
        std::string nodes;
        for (const auto& [child, child_path] : gone) {
            nodes += (nodes.empty() ? "" : ", ") + describe(child, child_path);
        }
        const std::size_t n = compound.children.size();
        if (has_share_equalizer(compound)) {
            changes_.push_back(describe(compound, path) + ": " + nodes +
                               " lost; its equalizer splits among the " + std::to_string(n) +
                               " children left");
            return;
        }
        const bool db = gone.front().first.range.has_value();
        for (const auto& [child, child_path] : gone) {
            if (db ? !child.range : !child.viewport) {
                throw DegradeRefused(describe(child, child_path) + " is lost and has " +
                                     (db ? "no range" : "neither a range nor a viewport") +
                                     " its siblings could draw instead: that part of the "
                                     "picture would be lost");
            }
        }
        for (const Compound& child : compound.children) {
            if (db ? !child.range : !child.viewport) {
                throw DegradeRefused(describe(compound, path) + ": " + nodes +
                                     " lost, but its children do not all have a " +
                                     (db ? "range" : "viewport") + " to share it out by");
            }
        }
        std::string shares;
        if (db) {
            double lo = 1;
            double hi = 0;
            auto extend = [&](const Compound& c) {
                lo = std::min(lo, c.range->start);
                hi = std::max(hi, c.range->end);
            };
            for (const auto& [child, child_path] : gone) extend(child);
            for (const Compound& child : compound.children) extend(child);
            const auto even = initial_split(Equalizer::Mode::db, n).ranges;
            for (std::size_t i = 0; i < n; ++i) {
                Range& r = *compound.children[i].range;
                r = {lo + even[i].start * (hi - lo), lo + even[i].end * (hi - lo)};
                if (i + 1 == n) r.end = hi;
                shares += (shares.empty() ? "" : ", ") + describe(r);
            }
        } else {
            double x0 = 1, y0 = 1, x1 = 0, y1 = 0;
            auto extend = [&](const Compound& c) {
                const Viewport& v = *c.viewport;
                x0 = std::min(x0, v.x);
                y0 = std::min(y0, v.y);
                x1 = std::max(x1, v.x + v.w);
                y1 = std::max(y1, v.y + v.h);
            };
            for (const auto& [child, child_path] : gone) extend(child);
            for (const Compound& child : compound.children) extend(child);
            const auto even = initial_split(Equalizer::Mode::two_d, n).viewports;
            for (std::size_t i = 0; i < n; ++i) {
                const Viewport& e = even[i];
                Viewport& v = *compound.children[i].viewport;
                v = {x0 + e.x * (x1 - x0), y0 + e.y * (y1 - y0), e.w * (x1 - x0), e.h * (y1 - y0)};
                shares += (shares.empty() ? "" : ", ") + describe(v);
            }
        }
        changes_.push_back(describe(compound, path) + ": " + nodes + " lost; the " +
                           std::to_string(n) + " children left draw " +
                           (db ? "ranges " : "viewports ") + shares);
    }

    // The compound composited on a lost node: it goes to the channel of
    // its first child left, which draws in a window of the same size.
    void move(Compound& compound, const std::string& from, const std::vector<int>& path) {
        const std::string to = effective(compound.children.front(), from);
        if (homes_.at(to).shape != homes_.at(from).shape) {
            throw DegradeRefused(describe(compound, path) + ": its channel \"" + from +
                                 "\" is on lost node " + node_of(from) + " and channel \"" + to +
                                 "\" of its first child left is not of the same size");
        }
        if (Segment* segment = path.size() == 1 ? segment_of(compound) : nullptr) {
            segment->channel = to;
        } else {
            compound.channel = to;
        }
        changes_.push_back(describe(compound, path) + ": moved from channel \"" + from +
                           "\" of lost node " + node_of(from) + " to channel \"" + to +
                           "\" of node " + node_of(to));
    }

    void drop_inputs(std::vector<Compound>& compounds) {
        for (Compound& compound : compounds) {
            std::erase_if(compound.input_frames,
                          [&](const Frame& f) { return dropped_frames_.contains(f.name); });
            drop_inputs(compound.children);
        }
    }

    Config& config_;
    std::set<std::string> lost_nodes_;
    std::map<std::string, ChannelHome> homes_;
    std::vector<std::string> channel_names_;  // by index over the config
    std::set<std::string> dropped_frames_;
    std::vector<std::string> changes_;
};

}  // namespace

Degraded degrade(const Config& config, const std::set<std::string>& lost) {
    Degraded out{config, {}};
    out.changes = Pruner(out.config, lost).run();
    return out;
}

}  // namespace tessera::core
