// FramePlan: what the planner decides for one frame. For every channel its
// ordered tasks; for every task the pixel viewport, frustum, view matrix,
// data range, eye, buffers to read back and the frame routing. Nothing here
// refers to the config text any more: a render client executes a plan
// without knowing compounds exist.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tessera/core/anaglyph.hpp"
#include "tessera/core/color_format.hpp"
#include "tessera/core/config.hpp"

namespace tessera::core {

// Column-major 4×4, as OpenGL and VTK's SetMatrix-after-transpose expect.
using Matrix4 = std::array<double, 16>;

struct PlanFrustum {
    double left = -1, right = 1, bottom = -1, top = 1, near = .1, far = 100;
    friend bool operator==(const PlanFrustum&, const PlanFrustum&) = default;
};

enum class TaskKind : std::uint8_t { clear, draw, readback, assemble };
enum class CompositeOp : std::uint8_t { tile, depth, alpha };

// An input frame of an assemble task: which output frame, from which
// channel, and how it is composited into this channel.
struct FrameInput {
    std::string name;          // the output frame's name
    std::string from_channel;  // the channel whose readback produced it
    CompositeOp op = CompositeOp::tile;
    // Composite order: ties in depth go to the lower order; alpha goes back
    // to front by order. In a blend the channel's own pixels (the slab it
    // drew, and blended since) take the lowest order no input of its
    // assemble has, which the planner leaves free at the slab's place.
    int order = 0;
    PixelViewport pixel_viewport;        // where the frame lands in this channel's window
    PixelViewport destination_viewport;  // the same in the destination channel
    ColorFormat color_format = ColorFormat::rgba8;  // what its producer reads it back in
};

struct PlanTask {
    TaskKind kind = TaskKind::draw;
    int destination = 0;                 // index into FramePlan::destinations
    std::string compound;                // compound_path() of the compound it comes from, for
                                         // the statistics the equalizers read
    PixelViewport pixel_viewport;        // within the channel's window
    PixelViewport destination_viewport;  // where these pixels land in the destination channel
    PlanFrustum frustum;
    Matrix4 view_matrix{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    Range range;
    Eye eye = Eye::cyclop;
    BufferMask buffers;                    // readback: what to read; clear: what to clear
    std::string output_frame;              // readback only
    // Readback only: the format its color is read in. Frames that blend
    // are read in floats (see planner.cpp, frame_color).
    ColorFormat color_format = ColorFormat::rgba8;
    std::vector<FrameInput> input_frames;  // assemble only
};

struct ChannelPlan {
    std::string channel;
    std::string node;
    std::string pipe;
    std::string window;
    PixelViewport window_size;  // the window's pixel size; x, y = 0
    // What the window's draws accumulate in: its `planes_color`, or floats
    // where it draws or blends a frame read back in floats.
    ColorFormat planes_color = ColorFormat::rgba8;
    std::vector<PlanTask> tasks;
};

// A root compound's destination channel: what a screen or the stream shows.
struct Destination {
    std::string channel;
    PixelViewport size;            // x, y = 0
    PixelViewport pixel_viewport;  // in the channel's window: a view covers part of a segment
    EyeMask eyes;                  // the eyes shown: LEFT and RIGHT for a stereo view
    // Set: the two eyes are shown as one image (`stereo_mode ANAGLYPH`);
    // unset: one image per eye.
    std::optional<Anaglyph> anaglyph;
};

struct FramePlan {
    std::uint64_t frame = 0;
    std::vector<Destination> destinations;  // one per active root compound
    std::vector<ChannelPlan> channels;
    std::vector<std::vector<std::string>> swap_barriers;  // channel names per barrier
    // Drawn at the session's interactive quality (PlanRequest::interactive).
    bool interactive = false;
};

}  // namespace tessera::core
