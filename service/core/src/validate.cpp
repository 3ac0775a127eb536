#include "tessera/core/validate.hpp"

#include <algorithm>
#include <map>
#include <optional>
#include <string>

#include "number_text.hpp"

namespace tessera::core {

namespace {

// Configs write thirds with four decimals ([ .6667 .3334 .3334 .3334 ]), so
// x + w may exceed 1 by 1e-4; Equalizer clips such viewports to the parent.
// 1e-3 absorbs that rounding and is under one pixel of a 1000-pixel channel.
constexpr double fraction_tolerance = 1e-3;

std::string text(const Viewport& v) {
    return "[ " + detail::number_text(v.x) + " " + detail::number_text(v.y) + " " +
           detail::number_text(v.w) + " " + detail::number_text(v.h) + " ]";
}

std::string located(const SourceLocation& where) {
    if (where.line == 0) return where.file;
    return where.file + ":" + std::to_string(where.line) + ":" + std::to_string(where.column);
}

std::string quoted(const std::string& name) { return "\"" + name + "\""; }

std::string ref_text(const Ref& ref) {
    if (const int* index = std::get_if<int>(&ref)) return "index " + std::to_string(*index);
    return quoted(std::get<std::string>(ref));
}

template <typename T>
std::string known_names(const std::vector<T>& items) {
    std::string out;
    for (const T& item : items) {
        if (item.name.empty()) continue;
        if (!out.empty()) out += ", ";
        out += item.name;
    }
    return out.empty() ? "none named" : out;
}

std::string plural(std::size_t n, const std::string& word) {
    if (n == 1) return "1 " + word;
    return std::to_string(n) + " " + word + (word.ends_with('s') ? "es" : "s");
}

// The position of ref in items: an index in range or a name that matches.
template <typename T>
std::optional<std::size_t> find(const std::vector<T>& items, const Ref& ref) {
    if (const int* index = std::get_if<int>(&ref)) {
        if (*index >= 0 && static_cast<std::size_t>(*index) < items.size())
            return static_cast<std::size_t>(*index);
        return std::nullopt;
    }
    const std::string& name = std::get<std::string>(ref);
    for (std::size_t i = 0; i < items.size(); ++i) {
        if (items[i].name == name) return i;
    }
    return std::nullopt;
}

std::string describe(const Compound& c) {
    if (!c.name.empty()) return "compound " + quoted(c.name);
    if (c.where.line == 0) return "compound " + c.where.file;
    return "compound at " + std::to_string(c.where.line) + ":" + std::to_string(c.where.column);
}

bool has_eye_pass(EyeMask eyes) { return eyes.has(Eye::left) || eyes.has(Eye::right); }

class Validator {
public:
    std::vector<ConfigError> run(const ConfigFile& file) {
        for (const Config& c : file.configs) config(c);
        return std::move(errors_);
    }

private:
    // What a compound inherits from its ancestors, as far as checks need it.
    struct Context {
        std::string channel;         // the resolved channel name; empty when unknown
        const View* view = nullptr;  // of a view/segment destination
        const Segment* segment = nullptr;
        std::string view_text;     // how messages name that view
        bool stereo_mode = false;  // a `stereo_mode` attribute on the way down
        std::optional<int> phase;  // DPlex: the frame phase this subtree runs in
        int period = 1;            // … of this many frames
    };

    struct FrameUse {
        std::string name;
        const Compound* compound;
        std::optional<int> phase;
        SourceLocation where;
    };

    // One root compound's frames: Equalizer links frames by name within
    // one compound tree, so trees of different layouts may reuse names.
    struct Tree {
        std::vector<FrameUse> outputs;
        std::vector<FrameUse> inputs;
    };

    void fault(const SourceLocation& where, std::string message) {
        errors_.emplace_back(where, std::move(message));
    }

    void fraction(const Viewport& v, const SourceLocation& where, const std::string& what) {
        if (!(v.w > 0) || !(v.h > 0)) {
            fault(where, what + " viewport " + text(v) + " is empty");
        } else if (!(v.x >= -fraction_tolerance) || !(v.y >= -fraction_tolerance) ||
                   !(v.x + v.w <= 1 + fraction_tolerance) ||
                   !(v.y + v.h <= 1 + fraction_tolerance)) {
            fault(where, what + " viewport " + text(v) + " is outside [0,1]");
        }
    }

    void range(const Range& r, const SourceLocation& where) {
        const std::string shown =
            "[ " + detail::number_text(r.start) + " " + detail::number_text(r.end) + " ]";
        if (!(r.start >= 0) || !(r.end <= 1)) {
            fault(where, "range " + shown + " is outside [0,1]");
        } else if (!(r.start < r.end)) {
            fault(where, "range " + shown + " is empty");
        }
    }

    template <typename T>
    void unique(const std::vector<const T*>& items, const std::string& what) {
        std::map<std::string, SourceLocation> seen;
        for (const T* item : items) {
            if (item->name.empty()) continue;
            const auto [it, inserted] = seen.emplace(item->name, item->where);
            if (!inserted)
                fault(item->where, "duplicate " + what + " name " + quoted(item->name) +
                                       " (first at " + located(it->second) + ")");
        }
    }
    template <typename T>
    void unique(const std::vector<T>& items, const std::string& what) {
        std::vector<const T*> pointers;
        for (const T& item : items) pointers.push_back(&item);
        unique(pointers, what);
    }

    // ---- resources and display description ----------------------------

    void config(const Config& c) {
        config_ = &c;
        channels_.clear();
        if (c.latency && *c.latency < 0)
            fault(c.where, "latency must be >= 0, got " + std::to_string(*c.latency));
        unique(c.nodes, "node");
        for (const Node& n : c.nodes) {
            for (const Pipe& p : n.pipes) {
                for (const Window& w : p.windows) window(w);
            }
        }
        unique(channels_, "channel");
        unique(c.observers, "observer");
        unique(c.layouts, "layout");
        for (const Layout& l : c.layouts) layout(l);
        unique(c.canvases, "canvas");
        for (const Canvas& cv : c.canvases) canvas(cv);
        for (const Compound& root : c.compounds) {
            Tree tree;
            compound(root, Context{}, tree);
            frames(tree);
        }
    }

    void window(const Window& w) {
        if (w.viewport) {
            if (const auto* pixels = std::get_if<PixelViewport>(&*w.viewport)) {
                if (pixels->empty())
                    fault(w.where, "window viewport [ " + std::to_string(pixels->x) + " " +
                                       std::to_string(pixels->y) + " " + std::to_string(pixels->w) +
                                       " " + std::to_string(pixels->h) + " ] is empty");
            } else {
                fraction(std::get<Viewport>(*w.viewport), w.where, "window");
            }
        }
        for (const Channel& ch : w.channels) {
            if (ch.viewport) fraction(*ch.viewport, ch.where, "channel");
            if (ch.pixel_viewport && ch.pixel_viewport->empty())
                fault(ch.where, "channel viewport [ " + std::to_string(ch.pixel_viewport->x) + " " +
                                    std::to_string(ch.pixel_viewport->y) + " " +
                                    std::to_string(ch.pixel_viewport->w) + " " +
                                    std::to_string(ch.pixel_viewport->h) + " ] is empty");
            channels_.push_back(&ch);
        }
    }

    void layout(const Layout& l) {
        unique(l.views, "view");
        for (const View& v : l.views) {
            if (v.viewport) fraction(*v.viewport, v.where, "view");
            if (v.observer && !find(config_->observers, *v.observer))
                fault(v.where, "unknown observer " + ref_text(*v.observer) + " (" +
                                   plural(config_->observers.size(), "observer") + ": " +
                                   known_names(config_->observers) + ")");
        }
    }

    std::string channel_names() const {
        std::string out;
        for (const Channel* ch : channels_) {
            if (ch->name.empty()) continue;
            if (!out.empty()) out += ", ";
            out += ch->name;
        }
        return out.empty() ? "none named" : out;
    }

    // The name of the channel ref denotes, or empty after a fault.
    std::string resource_channel(const Ref& ref, const SourceLocation& where) {
        if (const int* index = std::get_if<int>(&ref)) {
            if (*index >= 0 && static_cast<std::size_t>(*index) < channels_.size())
                return channels_[static_cast<std::size_t>(*index)]->name;
            fault(where, "channel index " + std::to_string(*index) + " out of range (" +
                             plural(channels_.size(), "channel") + ")");
            return {};
        }
        const std::string& name = std::get<std::string>(ref);
        for (const Channel* ch : channels_) {
            if (ch->name == name) return name;
        }
        fault(where, "unknown channel " + quoted(name) + " (known: " + channel_names() + ")");
        return {};
    }

    void canvas(const Canvas& c) {
        for (const Ref& l : c.layouts) {
            const int* index = std::get_if<int>(&l);
            if (index && *index == layout_off) continue;
            if (!find(config_->layouts, l))
                fault(c.where, "unknown layout " + ref_text(l) + " (" +
                                   plural(config_->layouts.size(), "layout") + ": " +
                                   known_names(config_->layouts) + ")");
        }
        unique(c.segments, "segment");
        for (const Segment& s : c.segments) {
            if (s.viewport) fraction(*s.viewport, s.where, "segment");
            if (s.channel) resource_channel(*s.channel, s.channel_where);
        }
    }

    // ---- compounds -------------------------------------------------------

    // Resolves `channel ( canvas segment layout view )` into ctx, with
    // Equalizer's defaults: the first canvas, its first segment, its first
    // layout and that layout's first view.
    void destination(const ViewSegmentRef& ref, const SourceLocation& where, Context& ctx) {
        ctx.channel.clear();
        ctx.view = nullptr;
        ctx.segment = nullptr;
        const Config& c = *config_;
        const Ref canvas_ref = ref.canvas.value_or(0);
        const auto canvas_index = find(c.canvases, canvas_ref);
        if (!canvas_index) {
            fault(where, "unknown canvas " + ref_text(canvas_ref) + " (" +
                             plural(c.canvases.size(), "canvas") + ": " + known_names(c.canvases) +
                             ")");
            return;
        }
        const Canvas& canvas = c.canvases[*canvas_index];
        const std::string canvas_text =
            canvas.name.empty() ? std::to_string(*canvas_index) : quoted(canvas.name);
        const Ref segment_ref = ref.segment.value_or(0);
        const auto segment_index = find(canvas.segments, segment_ref);
        if (!segment_index) {
            fault(where, "unknown segment " + ref_text(segment_ref) + " of canvas " + canvas_text +
                             " (" + plural(canvas.segments.size(), "segment") + ")");
            return;
        }
        const Segment& segment = canvas.segments[*segment_index];
        std::optional<std::size_t> layout_index;
        if (ref.layout) {
            layout_index = find(c.layouts, *ref.layout);
            if (!layout_index) {
                fault(where, "unknown layout " + ref_text(*ref.layout) + " (" +
                                 plural(c.layouts.size(), "layout") + ": " +
                                 known_names(c.layouts) + ")");
                return;
            }
            const bool on_canvas =
                std::any_of(canvas.layouts.begin(), canvas.layouts.end(),
                            [&](const Ref& l) { return find(c.layouts, l) == layout_index; });
            if (!on_canvas) {
                fault(where,
                      "layout " + ref_text(*ref.layout) + " is not on canvas " + canvas_text);
                return;
            }
        } else {
            for (const Ref& l : canvas.layouts) {
                layout_index = find(c.layouts, l);
                if (layout_index) break;
            }
            if (!layout_index) {
                fault(where, "canvas " + canvas_text + " has no layout to take the view from");
                return;
            }
        }
        const Layout& layout = c.layouts[*layout_index];
        const Ref view_ref = ref.view.value_or(0);
        const auto view_index = find(layout.views, view_ref);
        const std::string layout_text =
            layout.name.empty() ? std::to_string(*layout_index) : quoted(layout.name);
        if (!view_index) {
            fault(where, "unknown view " + ref_text(view_ref) + " of layout " + layout_text + " (" +
                             plural(layout.views.size(), "view") + ")");
            return;
        }
        ctx.view = &layout.views[*view_index];
        ctx.segment = &segment;
        ctx.view_text =
            "view " +
            (ctx.view->name.empty() ? std::to_string(*view_index) : quoted(ctx.view->name)) +
            " of layout " + layout_text;
        // Equalizer generates the destination channel as a copy of the
        // segment's channel, name included; default frame names use it.
        if (segment.channel) {
            const auto* name = std::get_if<std::string>(&*segment.channel);
            if (name) {
                ctx.channel = *name;
            } else {
                const int index = std::get<int>(*segment.channel);
                if (index >= 0 && static_cast<std::size_t>(index) < channels_.size())
                    ctx.channel = channels_[static_cast<std::size_t>(index)]->name;
            }
        }
    }

    // A MONO view renders only the cyclop eye, so an eye pass of only LEFT
    // and/or RIGHT renders nothing there. Equalizer's own configs list
    // CYCLOP beside LEFT or RIGHT to stay useful in both modes. Stereo is
    // also available where a segment shows one eye (passive stereo) or a
    // `stereo_mode` attribute asks for anaglyph, passive or quad stereo; a
    // plain channel destination leaves stereo to the window, as in the
    // paper's form, which has no views.
    void stereo(const Compound& c, const Context& ctx) {
        if (!c.eyes || !has_eye_pass(*c.eyes) || c.eyes->has(Eye::cyclop)) return;
        if (ctx.stereo_mode || !ctx.view) return;
        if (ctx.segment && ctx.segment->eyes && has_eye_pass(*ctx.segment->eyes)) return;
        if (ctx.view->mode == View::Mode::stereo) return;
        const bool both = c.eyes->has(Eye::left) && c.eyes->has(Eye::right);
        const std::string eyes = both                     ? "[ LEFT RIGHT ]"
                                 : c.eyes->has(Eye::left) ? "[ LEFT ]"
                                                          : "[ RIGHT ]";
        fault(c.where, "eye pass " + eyes + " renders nothing: " + ctx.view_text +
                           " is MONO (set its mode STEREO or add CYCLOP)");
    }

    void compound(const Compound& c, Context ctx, Tree& tree) {
        if (c.channel) {
            if (const auto* name = std::get_if<std::string>(&*c.channel)) {
                ctx.view = nullptr;
                ctx.segment = nullptr;
                ctx.channel = resource_channel(*name, c.channel_where);
            } else {
                destination(std::get<ViewSegmentRef>(*c.channel), c.channel_where, ctx);
            }
        }
        if (std::any_of(c.attributes.begin(), c.attributes.end(),
                        [](const Attribute& a) { return a.name == "stereo_mode"; }))
            ctx.stereo_mode = true;
        if (c.phase) ctx.phase = c.phase;
        if (c.period) ctx.period = *c.period;
        if (c.period && *c.period < 1) {
            fault(c.where, "period " + std::to_string(*c.period) + ": expected 1 or more");
        } else if ((c.phase || c.period) &&
                   (ctx.phase.value_or(0) < 0 || ctx.phase.value_or(0) >= ctx.period)) {
            fault(c.where, "phase " + std::to_string(ctx.phase.value_or(0)) +
                               ": expected 0 to period - 1 (period " + std::to_string(ctx.period) +
                               ")");
        }
        if (c.viewport) fraction(*c.viewport, c.where, "compound");
        if (c.range) range(*c.range, c.where);
        stereo(c, ctx);
        for (const Frame& f : c.output_frames) {
            if (f.viewport) fraction(*f.viewport, f.where, "output frame");
            const std::string name = f.name.empty() ? "frame." + ctx.channel : f.name;
            if (f.name.empty() && ctx.channel.empty()) continue;  // the unknown channel is reported
            tree.outputs.push_back(FrameUse{name, &c, ctx.phase, f.where});
        }
        for (const Frame& f : c.input_frames)
            tree.inputs.push_back(FrameUse{f.name, &c, ctx.phase, f.where});
        for (const Compound& child : c.children) compound(child, ctx, tree);
    }

    // ---- frame routing ---------------------------------------------------

    void frames(const Tree& tree) {
        // Same-named output frames are one frame read back in turns only
        // under DPlex, where each compound runs in its own phase.
        std::map<std::string, const FrameUse*> first;
        for (const FrameUse& out : tree.outputs) {
            const auto [it, inserted] = first.emplace(out.name, &out);
            if (!inserted) {
                const FrameUse& earlier = *it->second;
                const bool phased = out.phase && earlier.phase && *out.phase != *earlier.phase;
                if (!phased)
                    fault(out.where, "duplicate output frame name " + quoted(out.name) +
                                         " (first at " + located(earlier.where) + ")");
            }
        }
        for (const FrameUse& in : tree.inputs) {
            if (first.count(in.name)) continue;
            std::string known;
            for (const auto& [name, use] : first) known += (known.empty() ? "" : ", ") + name;
            fault(in.where, "input frame " + quoted(in.name) +
                                " has no matching output frame (output frames of this compound "
                                "tree: " +
                                (known.empty() ? "none" : known) + ")");
        }
        cycles(tree);
    }

    // A compound waits on the compounds whose output frames it takes in.
    void cycles(const Tree& tree) {
        std::map<const Compound*, std::vector<std::pair<const Compound*, std::string>>> waits;
        for (const FrameUse& in : tree.inputs) {
            for (const FrameUse& out : tree.outputs) {
                if (out.name == in.name) waits[in.compound].emplace_back(out.compound, in.name);
            }
        }
        enum class Mark { none, active, done };
        std::map<const Compound*, Mark> marks;
        std::vector<std::pair<const Compound*, std::string>> stack;  // compound, frame it waits for
        bool reported = false;
        auto visit = [&](auto&& self, const Compound* c) -> void {
            marks[c] = Mark::active;
            for (const auto& [producer, frame] : waits[c]) {
                if (reported) return;
                stack.emplace_back(c, frame);
                if (marks[producer] == Mark::active) {
                    report_cycle(stack, producer);
                    reported = true;
                    return;
                }
                if (marks[producer] == Mark::none) self(self, producer);
                stack.pop_back();
            }
            marks[c] = Mark::done;
        };
        for (const FrameUse& in : tree.inputs) {
            if (reported) return;
            if (marks[in.compound] == Mark::none) visit(visit, in.compound);
        }
    }

    void report_cycle(const std::vector<std::pair<const Compound*, std::string>>& stack,
                      const Compound* start) {
        auto begin = std::find_if(stack.begin(), stack.end(),
                                  [&](const auto& entry) { return entry.first == start; });
        std::string message = "frame routing cycle: " + describe(*start);
        for (auto it = begin; it != stack.end(); ++it) {
            const Compound* next = (it + 1 != stack.end()) ? (it + 1)->first : start;
            message += " waits for frame " + quoted(it->second) + " from " + describe(*next);
        }
        fault(start->where, message);
    }

    std::vector<ConfigError> errors_;
    const Config* config_ = nullptr;
    std::vector<const Channel*> channels_;
};

}  // namespace

std::vector<ConfigError> validation_errors(const ConfigFile& file) { return Validator().run(file); }

void validate(const ConfigFile& file) {
    std::vector<ConfigError> errors = validation_errors(file);
    if (!errors.empty()) throw errors.front();
}

}  // namespace tessera::core
