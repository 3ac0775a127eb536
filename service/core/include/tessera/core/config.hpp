// The config model: resources (node / pipe / window / channel), the
// Equalizer 1.x display description (observer, layout / view, canvas /
// segment) and the compound tree. One model for the `.eqc` text form and the
// protobuf JSON form; both round-trip through it.
//
// Attributes a compound inherits from its parent are `std::optional`: unset
// means "inherit", which the planner resolves. Every element remembers where
// it came from so that validation and the planner can name the place.
//
// operator== compares meaning, not origin: it ignores every `where`, so a
// config read from text equals the same config read back from its printed
// or JSON form.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "tessera/core/pixel_viewport.hpp"

namespace tessera::core {

struct SourceLocation {
    std::string file;
    int line = 0;    // 1-based; 0 when the element was not read from text
    int column = 0;  // 1-based
};

struct Vec3 {
    double x = 0, y = 0, z = 0;
    friend bool operator==(const Vec3&, const Vec3&) = default;
};

// Fractions of the parent: [x y w h], origin bottom-left as in OpenGL.
struct Viewport {
    double x = 0, y = 0, w = 1, h = 1;
    friend bool operator==(const Viewport&, const Viewport&) = default;
};

// A window's viewport is given either in pixels or as fractions of the
// screen; Equalizer decides by value (any component > 1 means pixels).
using WindowViewport = std::variant<Viewport, PixelViewport>;

// Data range [start end) of the unit interval, for sort-last decomposition.
struct Range {
    double start = 0, end = 1;
    friend bool operator==(const Range&, const Range&) = default;
};

// Bit masks, so that a compound's `eye [ LEFT RIGHT ]` is one value.
enum class Eye : std::uint8_t { cyclop = 1, left = 2, right = 4 };
enum class Task : std::uint8_t { clear = 1, draw = 2, assemble = 4, readback = 8 };
enum class Buffer : std::uint8_t { color = 1, depth = 2 };

template <typename E>
struct Mask {
    std::uint8_t bits = 0;
    constexpr Mask() = default;
    constexpr Mask(E e) : bits(static_cast<std::uint8_t>(e)) {}  // NOLINT: a flag is a mask
    constexpr static Mask from_bits(std::uint8_t b) {
        Mask m;
        m.bits = b;
        return m;
    }
    constexpr bool has(E e) const { return bits & static_cast<std::uint8_t>(e); }
    constexpr bool empty() const { return bits == 0; }
    constexpr Mask operator|(Mask o) const { return from_bits(bits | o.bits); }
    constexpr Mask operator&(Mask o) const { return from_bits(bits & o.bits); }
    friend constexpr bool operator==(Mask, Mask) = default;
};
using EyeMask = Mask<Eye>;
using TaskMask = Mask<Task>;
using BufferMask = Mask<Buffer>;

constexpr TaskMask all_tasks() {
    return TaskMask(Task::clear) | Task::draw | Task::assemble | Task::readback;
}

// A setting written as `name value` in `global { }` or `attributes { }`.
// The value keeps its text form (ON, 0.05, "ssh", [ RED GREEN ]) because
// most are hints for window systems the planner never interprets.
struct Attribute {
    std::string name;
    std::string value;
    SourceLocation where;
    friend bool operator==(const Attribute& a, const Attribute& b) {
        return a.name == b.name && a.value == b.value;
    }
};

// ---- frusta -------------------------------------------------------------

// A physical screen rectangle, in meters, in the observer's space.
struct Wall {
    enum class Type : std::uint8_t { fixed, hmd };
    Vec3 bottom_left{-.8, -.5, -1};
    Vec3 bottom_right{.8, -.5, -1};
    Vec3 top_left{-.8, .5, -1};
    Type type = Type::fixed;
    friend bool operator==(const Wall&, const Wall&) = default;
};

// A projector: origin, distance to the screen, field of view (degrees) and
// orientation as head, pitch, roll (degrees).
struct Projection {
    Vec3 origin{0, 0, 0};
    double distance = 1;
    std::array<double, 2> fov{50, 50};
    Vec3 hpr{0, 0, 0};
    friend bool operator==(const Projection&, const Projection&) = default;
};

using Frustum = std::variant<Wall, Projection>;

// ---- resources ----------------------------------------------------------

struct Channel {
    std::string name;
    std::optional<Viewport> viewport;  // within its window; unset = whole window
    // Set instead of viewport where the text gives pixels (any value > 1,
    // Equalizer's rule as for windows).
    std::optional<PixelViewport> pixel_viewport;
    std::vector<Attribute> attributes;
    SourceLocation where;
    friend bool operator==(const Channel& a, const Channel& b) {
        return a.name == b.name && a.viewport == b.viewport &&
               a.pixel_viewport == b.pixel_viewport && a.attributes == b.attributes;
    }
};

struct Window {
    std::string name;
    std::optional<WindowViewport> viewport;
    std::vector<Attribute> attributes;
    std::vector<Channel> channels;
    SourceLocation where;
    friend bool operator==(const Window& a, const Window& b) {
        return a.name == b.name && a.viewport == b.viewport && a.attributes == b.attributes &&
               a.channels == b.channels;
    }
};

struct Pipe {
    std::string name;
    std::optional<int> device;  // GPU index on the node
    std::optional<int> port;    // X server port, kept for compatibility
    std::vector<Attribute> attributes;
    std::vector<Window> windows;
    SourceLocation where;
    friend bool operator==(const Pipe& a, const Pipe& b) {
        return a.name == b.name && a.device == b.device && a.port == b.port &&
               a.attributes == b.attributes && a.windows == b.windows;
    }
};

struct Connection {
    std::vector<Attribute> attributes;  // hostname, port, type, …
    SourceLocation where;
    friend bool operator==(const Connection& a, const Connection& b) {
        return a.attributes == b.attributes;
    }
};

struct Node {
    std::string name;
    std::optional<std::string> host;  // `host "name"`; where to place the node
    bool app_node = false;            // `appNode { }`: the application's own process
    std::vector<Connection> connections;
    std::vector<Attribute> attributes;
    std::vector<Pipe> pipes;
    SourceLocation where;
    friend bool operator==(const Node& a, const Node& b) {
        return a.name == b.name && a.host == b.host && a.app_node == b.app_node &&
               a.connections == b.connections && a.attributes == b.attributes && a.pipes == b.pipes;
    }
};

// ---- display description (Equalizer 1.x) --------------------------------

// A reference to an entity by index or by name: `observer 0`, `layout "Wall"`.
using Ref = std::variant<int, std::string>;

struct Observer {
    std::string name;
    std::vector<Attribute> attributes;  // eye_base, focus_distance, focus_mode, …
    SourceLocation where;
    friend bool operator==(const Observer& a, const Observer& b) {
        return a.name == b.name && a.attributes == b.attributes;
    }
};

struct View {
    enum class Mode : std::uint8_t { mono, stereo };
    std::string name;
    std::optional<Ref> observer;
    std::optional<Mode> mode;
    std::optional<Viewport> viewport;  // within the layout
    std::optional<Frustum> frustum;
    std::vector<Attribute> attributes;
    SourceLocation where;
    friend bool operator==(const View& a, const View& b) {
        return a.name == b.name && a.observer == b.observer && a.mode == b.mode &&
               a.viewport == b.viewport && a.frustum == b.frustum && a.attributes == b.attributes;
    }
};

struct Layout {
    std::string name;
    std::vector<View> views;
    SourceLocation where;
    friend bool operator==(const Layout& a, const Layout& b) {
        return a.name == b.name && a.views == b.views;
    }
};

struct SwapBarrier {
    std::string name;         // empty: one barrier per compound tree, Equalizer's default
    bool nv_group = false;    // `NV_group N` given: a hardware swap group is used
    bool nv_barrier = false;  // `NV_barrier N` given
    int nv_group_id = 0;      // N of `NV_group N`
    int nv_barrier_id = 0;    // N of `NV_barrier N`
    SourceLocation where;
    friend bool operator==(const SwapBarrier& a, const SwapBarrier& b) {
        return a.name == b.name && a.nv_group == b.nv_group && a.nv_barrier == b.nv_barrier &&
               a.nv_group_id == b.nv_group_id && a.nv_barrier_id == b.nv_barrier_id;
    }
};

struct Segment {
    std::string name;
    std::optional<Ref> channel;        // the resource channel showing this segment
    SourceLocation channel_where;      // of the `channel` attribute, for messages
    std::optional<Viewport> viewport;  // within the canvas
    std::optional<EyeMask> eyes;       // passive stereo: one eye per segment
    std::optional<Frustum> frustum;
    std::optional<SwapBarrier> swap_barrier;
    SourceLocation where;
    friend bool operator==(const Segment& a, const Segment& b) {
        return a.name == b.name && a.channel == b.channel && a.viewport == b.viewport &&
               a.eyes == b.eyes && a.frustum == b.frustum && a.swap_barrier == b.swap_barrier;
    }
};

// `layout OFF` in a canvas: a null layout, stored as this index.
inline constexpr int layout_off = -1;

struct Canvas {
    std::string name;
    std::vector<Ref> layouts;  // a null layout is written `layout OFF`: index layout_off
    std::optional<Frustum> frustum;
    std::optional<SwapBarrier> swap_barrier;
    std::vector<Segment> segments;
    SourceLocation where;
    friend bool operator==(const Canvas& a, const Canvas& b) {
        return a.name == b.name && a.layouts == b.layouts && a.frustum == b.frustum &&
               a.swap_barrier == b.swap_barrier && a.segments == b.segments;
    }
};

// ---- compounds ----------------------------------------------------------

// A destination channel generated from canvas × layout × segment × view:
// `channel ( canvas 0 segment 0 layout 0 view 0 )`. Unset parts default as in
// Equalizer (the first canvas, the canvas's first layout).
struct ViewSegmentRef {
    std::optional<Ref> canvas;
    std::optional<Ref> segment;
    std::optional<Ref> layout;
    std::optional<Ref> view;
    friend bool operator==(const ViewSegmentRef&, const ViewSegmentRef&) = default;
};

using ChannelRef = std::variant<std::string, ViewSegmentRef>;

struct Frame {
    enum class Type : std::uint8_t { memory, texture };
    std::string name;                   // empty: the default `frame.<channel>`
    std::optional<BufferMask> buffers;  // output frames only; unset = compound's buffers
    std::optional<Viewport> viewport;   // output frames only: part of the compound's viewport
    std::optional<Type> type;
    std::optional<std::array<double, 2>> zoom;  // refused by the planner
    SourceLocation where;
    friend bool operator==(const Frame& a, const Frame& b) {
        return a.name == b.name && a.buffers == b.buffers && a.viewport == b.viewport &&
               a.type == b.type && a.zoom == b.zoom;
    }
};

struct Equalizer {
    enum class Kind : std::uint8_t { load, tree, view, framerate, dfr, monitor, tile };
    enum class Mode : std::uint8_t { two_d, db, horizontal, vertical };
    Kind kind = Kind::load;
    std::optional<Mode> mode;
    std::optional<double> damping;
    std::optional<double> framerate;              // DFR_equalizer
    std::optional<std::array<int, 2>> tile_size;  // tile_equalizer
    std::vector<Attribute> attributes;            // anything else the block carried
    SourceLocation where;
    friend bool operator==(const Equalizer& a, const Equalizer& b) {
        return a.kind == b.kind && a.mode == b.mode && a.damping == b.damping &&
               a.framerate == b.framerate && a.tile_size == b.tile_size &&
               a.attributes == b.attributes;
    }
};

// The compositing schedule of a sort-last compound (sort_last_schedule.hpp):
// the planner writes its frames for the children instead of explicit ones.
enum class Compositing : std::uint8_t { direct_send, binary_swap, radix_k };

// A pixel or subpixel decomposition `[x y w h]` / `[index size]`; kept so
// that configs using them parse and the planner can refuse them by place.
struct PixelKernel {
    std::array<int, 4> values{};  // subpixel uses the first two: [index size]
    SourceLocation where;
    friend bool operator==(const PixelKernel& a, const PixelKernel& b) {
        return a.values == b.values;
    }
};

struct Compound {
    std::string name;
    std::optional<ChannelRef> channel;
    SourceLocation channel_where;  // of the `channel` attribute, for messages
    std::optional<TaskMask> tasks;
    std::optional<BufferMask> buffers;
    std::optional<Viewport> viewport;
    std::optional<Range> range;
    std::optional<EyeMask> eyes;
    std::optional<Frustum> frustum;
    std::optional<SwapBarrier> swap_barrier;
    std::optional<Compositing> compositing;
    std::optional<int> radix;  // radix_k's target group size k; unset: default_radix_k
    std::vector<Frame> input_frames;
    std::vector<Frame> output_frames;
    std::vector<Equalizer> equalizers;
    std::vector<Attribute> attributes;
    // DPlex: the compound draws frame N where N % period == phase.
    // Pixel, subpixel and zoom: parsed, refused by the planner.
    std::optional<int> period;
    std::optional<int> phase;
    std::optional<PixelKernel> pixel;
    std::optional<PixelKernel> subpixel;
    std::optional<std::array<double, 2>> zoom;
    std::vector<Compound> children;
    SourceLocation where;
    friend bool operator==(const Compound& a, const Compound& b) {
        return a.name == b.name && a.channel == b.channel && a.tasks == b.tasks &&
               a.buffers == b.buffers && a.viewport == b.viewport && a.range == b.range &&
               a.eyes == b.eyes && a.frustum == b.frustum && a.swap_barrier == b.swap_barrier &&
               a.compositing == b.compositing && a.radix == b.radix &&
               a.input_frames == b.input_frames && a.output_frames == b.output_frames &&
               a.equalizers == b.equalizers && a.attributes == b.attributes &&
               a.period == b.period && a.phase == b.phase && a.pixel == b.pixel &&
               a.subpixel == b.subpixel && a.zoom == b.zoom && a.children == b.children;
    }
};

struct Config {
    std::string name;
    std::optional<int> latency;  // l_config; Equalizer's default is 1
    std::vector<Attribute> attributes;
    std::vector<Node> nodes;
    std::vector<Observer> observers;
    std::vector<Layout> layouts;
    std::vector<Canvas> canvases;
    std::vector<Compound> compounds;
    SourceLocation where;
    friend bool operator==(const Config& a, const Config& b) {
        return a.name == b.name && a.latency == b.latency && a.attributes == b.attributes &&
               a.nodes == b.nodes && a.observers == b.observers && a.layouts == b.layouts &&
               a.canvases == b.canvases && a.compounds == b.compounds;
    }
};

// A whole `.eqc` file: header version, `global { }`, `server { }`.
struct ConfigFile {
    std::string version;  // "1.1" from `#Equalizer 1.1 ascii`; empty for the paper's form
    std::vector<Attribute> global;
    std::vector<Connection> server_connections;
    std::vector<Config> configs;
    friend bool operator==(const ConfigFile&, const ConfigFile&) = default;
};

}  // namespace tessera::core
