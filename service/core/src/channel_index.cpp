#include "channel_index.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <variant>

#include "tessera/core/config_error.hpp"
#include "tessera/core/default_name.hpp"
#include "tessera/core/tiling.hpp"

namespace tessera::core {

namespace {

// A channel's viewport in pixels (the text gave values above 1) must lie in
// its window; a fraction that overshoots the window by a printed digit's
// worth (`.6667 + .3334`) is cut at the edge the writer meant.
PixelViewport channel_pixels(const Channel& channel, const PixelViewport& window) {
    if (const auto& pixels = channel.pixel_viewport) {
        if (pixels->x < 0 || pixels->y < 0 || pixels->x + pixels->w > window.w ||
            pixels->y + pixels->h > window.h || pixels->empty()) {
            throw ConfigError(channel.where, "channel viewport [" + std::to_string(pixels->x) +
                                                 " " + std::to_string(pixels->y) + " " +
                                                 std::to_string(pixels->w) + " " +
                                                 std::to_string(pixels->h) + "] outside its " +
                                                 std::to_string(window.w) + "x" +
                                                 std::to_string(window.h) + " window");
        }
        return *pixels;
    }
    if (!channel.viewport) return window;
    const Viewport& vp = *channel.viewport;
    constexpr double printed_slack = 1e-3;
    Viewport clipped = vp;
    if (vp.x >= 0 && vp.y >= 0 && vp.x + vp.w <= 1 + printed_slack &&
        vp.y + vp.h <= 1 + printed_slack) {
        clipped.w = std::min(vp.w, 1 - vp.x);
        clipped.h = std::min(vp.h, 1 - vp.y);
    }
    try {
        return apply_viewport(window, clipped);
    } catch (const std::invalid_argument& error) {
        throw ConfigError(channel.where, std::string("channel viewport: ") + error.what());
    }
}

PixelViewport window_size(const Window& window, const PlanRequest& request) {
    if (request.window) return {0, 0, request.window->w, request.window->h};
    if (!window.viewport) return {0, 0, request.screen.w, request.screen.h};
    if (const auto* pixels = std::get_if<PixelViewport>(&*window.viewport)) {
        return {0, 0, pixels->w, pixels->h};
    }
    try {
        const PixelViewport on_screen = apply_viewport({0, 0, request.screen.w, request.screen.h},
                                                       std::get<Viewport>(*window.viewport));
        return {0, 0, on_screen.w, on_screen.h};
    } catch (const std::invalid_argument& error) {
        throw ConfigError(window.where, std::string("window viewport: ") + error.what());
    }
}

// `pixels` of a window drawn at `scale` of its size: edges are scaled and
// rounded, so channels that share an edge still share it, and each keeps
// at least a pixel.
PixelViewport scaled(const PixelViewport& pixels, double scale) {
    if (scale == 1) return pixels;
    auto edge = [&](int at) { return int(std::lround(at * scale)); };
    const int x = edge(pixels.x), y = edge(pixels.y);
    return {x, y, std::max(1, edge(pixels.x + pixels.w) - x),
            std::max(1, edge(pixels.y + pixels.h) - y)};
}

// Equalizer's `planes_color`: bits per channel, or a float format by name.
// Integer depths map to the narrowest format holding them, half floats
// keeping 11 significant bits; AUTO, ON and OFF leave the default.
ColorFormat planes_color(const Window& window) {
    ColorFormat planes = ColorFormat::rgba8;
    for (const Attribute& a : window.attributes) {
        if (a.name != "planes_color") continue;
        if (a.value == "RGBA16F") {
            planes = ColorFormat::rgba16f;
        } else if (a.value == "RGBA32F") {
            planes = ColorFormat::rgba32f;
        } else if (a.value == "AUTO" || a.value == "ON" || a.value == "OFF") {
            planes = ColorFormat::rgba8;
        } else {
            int bits = 0;
            const auto [end, error] =
                std::from_chars(a.value.data(), a.value.data() + a.value.size(), bits);
            if (error != std::errc{} || end != a.value.data() + a.value.size() || bits < 1 ||
                bits > 32) {
                throw ConfigError(a.where, "planes_color " + a.value +
                                               ": expected bits per channel (1 to 32), RGBA16F, "
                                               "RGBA32F, AUTO, ON or OFF");
            }
            planes = bits <= 8    ? ColorFormat::rgba8
                     : bits <= 11 ? ColorFormat::rgba16f
                                  : ColorFormat::rgba32f;
        }
    }
    return planes;
}

}  // namespace

ChannelIndex::ChannelIndex(const Config& config, const PlanRequest& request) {
    if (!(request.resolution_scale > 0 && request.resolution_scale <= 1)) {
        throw std::invalid_argument("plan_frame: expected 0 < resolution_scale <= 1, got " +
                                    std::to_string(request.resolution_scale));
    }
    for (std::size_t n = 0; n < config.nodes.size(); ++n) {
        const Node& node = config.nodes[n];
        for (std::size_t p = 0; p < node.pipes.size(); ++p) {
            const Pipe& pipe = node.pipes[p];
            for (std::size_t w = 0; w < pipe.windows.size(); ++w) {
                const Window& window = pipe.windows[w];
                const PixelViewport size = window_size(window, request);
                const ColorFormat planes = planes_color(window);
                if (size.empty()) {
                    throw ConfigError(window.where,
                                      "window " + default_name(window.name, "window", w) +
                                          " has no pixels (" + std::to_string(size.w) + "x" +
                                          std::to_string(size.h) + ")");
                }
                for (const Channel& channel : window.channels) {
                    ChannelEntry entry;
                    entry.index = static_cast<int>(entries_.size());
                    entry.channel = default_name(channel.name, "channel", entries_.size());
                    entry.node = default_name(node.name, "node", n);
                    entry.pipe = default_name(pipe.name, "pipe", p);
                    entry.window = default_name(window.name, "window", w);
                    entry.window_size = size;
                    entry.planes_color = planes;
                    entry.pixel_viewport =
                        scaled(channel_pixels(channel, size), request.resolution_scale);
                    entry.model = &channel;
                    for (const ChannelEntry& other : entries_) {
                        if (other.channel == entry.channel) {
                            throw ConfigError(channel.where,
                                              "duplicate channel name \"" + entry.channel + "\"");
                        }
                    }
                    entries_.push_back(std::move(entry));
                }
            }
        }
    }
}

const ChannelEntry& ChannelIndex::find(const std::string& name, const SourceLocation& where) const {
    for (const ChannelEntry& entry : entries_) {
        if (entry.channel == name) return entry;
    }
    throw ConfigError(where, "unknown channel \"" + name + "\"");
}

const ChannelEntry& ChannelIndex::find(const Ref& ref, const SourceLocation& where) const {
    if (const auto* name = std::get_if<std::string>(&ref)) return find(*name, where);
    const int index = std::get<int>(ref);
    if (index < 0 || index >= static_cast<int>(entries_.size())) {
        throw ConfigError(where, "channel index " + std::to_string(index) +
                                     " out of range: the config has " +
                                     std::to_string(entries_.size()) + " channels");
    }
    return entries_[static_cast<std::size_t>(index)];
}

}  // namespace tessera::core
