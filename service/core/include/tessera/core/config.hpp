// The config model: resources (node / pipe / window / channel), the
// Equalizer 1.x display description (observer, layout / view, canvas /
// segment) and the compound tree. One model for the `.eqc` text form and the
// protobuf JSON form; both round-trip through it.
//
// Attributes a compound inherits from its parent are `std::optional`: unset
// means "inherit", which the planner resolves. Every element remembers where
// it came from so that validation and the planner can name the place.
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
    constexpr static Mask from_bits(std::uint8_t b) { Mask m; m.bits = b; return m; }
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
    std::vector<Attribute> attributes;
    SourceLocation where;
};

struct Window {
    std::string name;
    std::optional<WindowViewport> viewport;
    std::vector<Attribute> attributes;
    std::vector<Channel> channels;
    SourceLocation where;
};

struct Pipe {
    std::string name;
    std::optional<int> device;  // GPU index on the node
    std::optional<int> port;    // X server port, kept for compatibility
    std::vector<Attribute> attributes;
    std::vector<Window> windows;
    SourceLocation where;
};

struct Connection {
    std::vector<Attribute> attributes;  // hostname, port, type, …
    SourceLocation where;
};

struct Node {
    std::string name;
    std::optional<std::string> host;  // `host "name"`; where to place the node
    bool app_node = false;            // `appNode { }`: the application's own process
    std::vector<Connection> connections;
    std::vector<Attribute> attributes;
    std::vector<Pipe> pipes;
    SourceLocation where;
};

// ---- display description (Equalizer 1.x) --------------------------------

// A reference to an entity by index or by name: `observer 0`, `layout "Wall"`.
using Ref = std::variant<int, std::string>;

struct Observer {
    std::string name;
    std::vector<Attribute> attributes;  // eye_base, focus_distance, focus_mode, …
    SourceLocation where;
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
};

struct Layout {
    std::string name;
    std::vector<View> views;
    SourceLocation where;
};

struct SwapBarrier {
    std::string name;  // empty: one barrier per compound tree, Equalizer's default
    bool nv_group = false;
    bool nv_barrier = false;
    SourceLocation where;
};

struct Segment {
    std::string name;
    std::optional<Ref> channel;        // the resource channel showing this segment
    std::optional<Viewport> viewport;  // within the canvas
    std::optional<EyeMask> eyes;       // passive stereo: one eye per segment
    std::optional<Frustum> frustum;
    std::optional<SwapBarrier> swap_barrier;
    SourceLocation where;
};

struct Canvas {
    std::string name;
    std::vector<Ref> layouts;  // a null layout is written `layout OFF`
    std::optional<Frustum> frustum;
    std::optional<SwapBarrier> swap_barrier;
    std::vector<Segment> segments;
    SourceLocation where;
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
    std::string name;                  // empty: the default `frame.<channel>`
    std::optional<BufferMask> buffers;  // output frames only; unset = compound's buffers
    std::optional<Viewport> viewport;   // output frames only: part of the compound's viewport
    std::optional<Type> type;
    std::optional<std::array<double, 2>> zoom;  // refused by the planner
    SourceLocation where;
};

struct Equalizer {
    enum class Kind : std::uint8_t { load, tree, view, framerate, dfr, monitor, tile };
    enum class Mode : std::uint8_t { two_d, db, horizontal, vertical };
    Kind kind = Kind::load;
    std::optional<Mode> mode;
    std::optional<double> damping;
    std::optional<double> framerate;  // DFR_equalizer
    std::optional<std::array<int, 2>> tile_size;  // tile_equalizer
    std::vector<Attribute> attributes;  // anything else the block carried
    SourceLocation where;
};

// Sort-last shorthand on a DB compound: the planner generates the tile
// routing of Fig. 9 for the children instead of explicit frames.
enum class Compositing : std::uint8_t { direct_send, binary_swap };

// A pixel or subpixel decomposition `[x y w h]` / `[index size]`; kept so
// that configs using them parse and the planner can refuse them by place.
struct PixelKernel {
    std::array<int, 4> values{};
    SourceLocation where;
};

struct Compound {
    std::string name;
    std::optional<ChannelRef> channel;
    std::optional<TaskMask> tasks;
    std::optional<BufferMask> buffers;
    std::optional<Viewport> viewport;
    std::optional<Range> range;
    std::optional<EyeMask> eyes;
    std::optional<Frustum> frustum;
    std::optional<SwapBarrier> swap_barrier;
    std::optional<Compositing> compositing;
    std::vector<Frame> input_frames;
    std::vector<Frame> output_frames;
    std::vector<Equalizer> equalizers;
    std::vector<Attribute> attributes;
    // DPlex, pixel, subpixel and zoom: parsed, refused by the planner.
    std::optional<int> period;
    std::optional<int> phase;
    std::optional<PixelKernel> pixel;
    std::optional<PixelKernel> subpixel;
    std::optional<std::array<double, 2>> zoom;
    std::vector<Compound> children;
    SourceLocation where;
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
};

// A whole `.eqc` file: header version, `global { }`, `server { }`.
struct ConfigFile {
    std::string version;  // "1.1" from `#Equalizer 1.1 ascii`; empty for the paper's form
    std::vector<Attribute> global;
    std::vector<Connection> server_connections;
    std::vector<Config> configs;
};

}  // namespace tessera::core
