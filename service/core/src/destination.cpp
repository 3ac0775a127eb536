#include "destination.hpp"

#include <charconv>
#include <variant>

#include "tessera/core/config_error.hpp"
#include "tessera/core/frustum.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {

namespace {

template <typename T>
std::optional<std::size_t> find_named(const std::vector<T>& items, const Ref& ref) {
    if (const auto* index = std::get_if<int>(&ref)) {
        if (*index < 0 || *index >= static_cast<int>(items.size())) return std::nullopt;
        return static_cast<std::size_t>(*index);
    }
    const auto& name = std::get<std::string>(ref);
    for (std::size_t i = 0; i < items.size(); ++i) {
        if (items[i].name == name) return i;
    }
    return std::nullopt;
}

std::string describe(const Ref& ref) {
    if (const auto* index = std::get_if<int>(&ref)) return std::to_string(*index);
    return "\"" + std::get<std::string>(ref) + "\"";
}

template <typename T>
std::size_t resolve(const std::vector<T>& items, const std::optional<Ref>& ref, const char* kind,
                    const SourceLocation& where) {
    const Ref wanted = ref.value_or(Ref{0});
    if (const auto found = find_named(items, wanted)) return *found;
    throw ConfigError(where, std::string("unknown ") + kind + " " + describe(wanted) + " (" +
                                 std::to_string(items.size()) + " defined)");
}

Wall wall_of_frustum(const Frustum& frustum) {
    if (const auto* projection = std::get_if<Projection>(&frustum)) return wall_of(*projection);
    return std::get<Wall>(frustum);
}

double eye_base_of(const Config& config, const View& view) {
    if (!view.observer) return default_eye_base;
    const std::size_t index = resolve(config.observers, view.observer, "observer", view.where);
    const Observer& observer = config.observers[index];
    for (const Attribute& attribute : observer.attributes) {
        if (attribute.name != "eye_base") continue;
        double value = 0;
        const char* begin = attribute.value.data();
        const char* end = begin + attribute.value.size();
        const auto [last, error] = std::from_chars(begin, end, value);
        if (error != std::errc() || last != end || !(value >= 0)) {
            throw ConfigError(attribute.where,
                              "eye_base: expected a distance in meters, got " + attribute.value);
        }
        return value;
    }
    return default_eye_base;
}

// The eyes a compound tree names (its own and its descendants' `eye`).
EyeMask eyes_named(const Compound& compound) {
    EyeMask out = compound.eyes.value_or(EyeMask{});
    for (const Compound& child : compound.children) out = out | eyes_named(child);
    return out;
}

// A channel without a view has no mono or stereo mode to follow: it shows
// the eyes its compound tree names, the paper's stereo form (children
// `eye [ LEFT ]` and `eye [ RIGHT ]`), and else the cyclop eye alone.
ResolvedDestination resolve_channel(const ChannelIndex& channels, const std::string& name,
                                    const Compound& compound) {
    ResolvedDestination destination;
    destination.channel = &channels.find(name, compound.channel_where);
    destination.pixel_viewport = destination.channel->pixel_viewport;
    const EyeMask named = eyes_named(compound);
    destination.eyes = named.empty() ? EyeMask(Eye::cyclop) : named;
    destination.eye_base = default_eye_base;
    return destination;
}

}  // namespace

std::optional<ResolvedDestination> resolve_destination(const Config& config,
                                                       const ChannelIndex& channels,
                                                       const Compound& compound) {
    const ChannelRef& ref = *compound.channel;
    const SourceLocation& where = compound.channel_where;
    if (const auto* name = std::get_if<std::string>(&ref)) {
        return resolve_channel(channels, *name, compound);
    }
    const auto& view_segment = std::get<ViewSegmentRef>(ref);
    const Canvas& canvas =
        config.canvases[resolve(config.canvases, view_segment.canvas, "canvas", where)];
    if (canvas.layouts.empty()) return std::nullopt;
    const Ref& active = canvas.layouts.front();
    if (active == Ref{layout_off}) return std::nullopt;
    const std::size_t active_layout = resolve(config.layouts, active, "layout", canvas.where);
    // An unset layout is the config's first, as Equalizer's loader reads it;
    // compounds for the canvas's other layouts are written with `layout N`.
    const std::size_t layout_index = resolve(config.layouts, view_segment.layout, "layout", where);
    if (layout_index != active_layout) return std::nullopt;

    const Layout& layout = config.layouts[layout_index];
    const Segment& segment =
        canvas.segments[resolve(canvas.segments, view_segment.segment, "segment", where)];
    const View& view = layout.views[resolve(layout.views, view_segment.view, "view", where)];
    if (!segment.channel) {
        throw ConfigError(segment.where, "segment " + segment.name + " has no channel");
    }

    const Viewport segment_viewport = segment.viewport.value_or(Viewport{});
    const Viewport view_viewport = view.viewport.value_or(Viewport{});
    const std::optional<Viewport> overlap = intersect(segment_viewport, view_viewport);
    if (!overlap) {
        throw ConfigError(where, "view " + describe(view_segment.view.value_or(Ref{0})) +
                                     " does not overlap segment " +
                                     describe(view_segment.segment.value_or(Ref{0})));
    }
    const Viewport in_segment = relative_viewport(segment_viewport, *overlap);

    ResolvedDestination destination;
    destination.channel = &channels.find(*segment.channel, segment.channel_where);
    destination.pixel_viewport = apply_viewport(destination.channel->pixel_viewport, in_segment);
    // The most specific frustum wins: the view's own, then the segment's,
    // then the canvas's; each covers its own rectangle of the canvas.
    if (view.frustum) {
        destination.wall =
            sub_wall(wall_of_frustum(*view.frustum), relative_viewport(view_viewport, *overlap));
    } else if (segment.frustum) {
        destination.wall = sub_wall(wall_of_frustum(*segment.frustum), in_segment);
    } else if (canvas.frustum) {
        destination.wall = sub_wall(wall_of_frustum(*canvas.frustum), *overlap);
    }
    destination.eyes =
        view.mode == View::Mode::stereo ? EyeMask(Eye::left) | Eye::right : EyeMask(Eye::cyclop);
    if (segment.eyes) destination.eyes = destination.eyes & *segment.eyes;
    // A segment for eyes the view's mode does not draw (a CYCLOP segment of
    // a STEREO view, a LEFT one of a MONO view) shows nothing in this mode,
    // as in Equalizer, where its channel is idle until the mode changes.
    if (destination.eyes.empty()) return std::nullopt;
    destination.eye_base = eye_base_of(config, view);
    destination.swap_barrier = segment.swap_barrier ? segment.swap_barrier : canvas.swap_barrier;
    destination.barrier_scope =
        "canvas:" + canvas.name + "#" + std::to_string(&canvas - config.canvases.data());
    return destination;
}

DestinationKey destination_key(const Config& config, const ViewSegmentRef& ref,
                               const SourceLocation& where) {
    DestinationKey key;
    key.canvas = resolve(config.canvases, ref.canvas, "canvas", where);
    const Canvas& canvas = config.canvases[key.canvas];
    key.segment = resolve(canvas.segments, ref.segment, "segment", where);
    key.layout = resolve(config.layouts, ref.layout, "layout", where);
    key.view = resolve(config.layouts[key.layout].views, ref.view, "view", where);
    return key;
}

namespace {

// The compounds that start a destination: the first compound with a
// channel on each path from a root.
void destination_roots(const Compound& compound, std::vector<const Compound*>& out) {
    if (compound.channel) {
        out.push_back(&compound);
        return;
    }
    for (const Compound& child : compound.children) destination_roots(child, out);
}

}  // namespace

std::set<DestinationKey> named_destinations(const Config& config) {
    std::vector<const Compound*> roots;
    for (const Compound& compound : config.compounds) destination_roots(compound, roots);
    std::set<DestinationKey> named;
    for (const Compound* root : roots) {
        if (const auto* ref = std::get_if<ViewSegmentRef>(&*root->channel)) {
            named.insert(destination_key(config, *ref, root->channel_where));
        }
    }
    return named;
}

std::vector<Compound> implicit_compounds(const Config& config, const ChannelIndex& channels,
                                         const std::set<DestinationKey>& named) {
    std::vector<Compound> compounds;
    for (std::size_t c = 0; c < config.canvases.size(); ++c) {
        const Canvas& canvas = config.canvases[c];
        if (canvas.layouts.empty() || canvas.layouts.front() == Ref{layout_off}) continue;
        const std::size_t layout =
            resolve(config.layouts, canvas.layouts.front(), "layout", canvas.where);
        for (std::size_t s = 0; s < canvas.segments.size(); ++s) {
            const Segment& segment = canvas.segments[s];
            if (!segment.channel) continue;
            channels.find(*segment.channel, segment.channel_where);
            const auto& views = config.layouts[layout].views;
            for (std::size_t v = 0; v < views.size(); ++v) {
                if (named.contains(DestinationKey{c, s, layout, v})) continue;
                if (!intersect(segment.viewport.value_or(Viewport{}),
                               views[v].viewport.value_or(Viewport{}))) {
                    continue;
                }
                Compound compound;
                compound.channel = ViewSegmentRef{static_cast<int>(c), static_cast<int>(s),
                                                  static_cast<int>(layout), static_cast<int>(v)};
                compound.where = segment.where;
                compound.channel_where = segment.where;
                compounds.push_back(std::move(compound));
            }
        }
    }
    return compounds;
}

}  // namespace tessera::core
