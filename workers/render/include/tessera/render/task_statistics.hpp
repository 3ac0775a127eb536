// What a window did for one task and what it skipped: the equalizers read
// the times, the tests read the counters to prove that nothing the plan did
// not ask for was done.
#pragma once

#include <cstddef>
#include <string>

#include "tessera/core/frame_plan.hpp"

namespace tessera::render {

struct TaskStatistics {
    std::string channel;
    std::string compound;
    core::TaskKind kind = core::TaskKind::draw;
    core::Eye eye = core::Eye::cyclop;
    core::Range range;
    core::PixelViewport pixel_viewport;
    double seconds = 0;  // wall time of the task on its pipe's thread

    // draw
    bool unchanged = false;        // same draw as last time: the frame was kept, not drawn again
    std::size_t pieces = 0;        // props of the range
    std::size_t pieces_drawn = 0;  // of those, the ones not culled by the tile's frustum
    std::size_t triangles = 0;     // in the range's pieces, at the detail drawn
    bool interactive = false;      // drawn at an interactive quality
    // What the draw ran, as VTK reports it after the render: each is off
    // unless the scene lists its effect.
    int samples = 0;  // multisamples, as the GL made the framebuffer
    bool lighting = false;
    bool depth_peeling = false;  // only for translucent meshes
    bool shadows = false;        // shadow maps baked

    // readback
    bool color = false;
    bool depth = false;           // float depth read: only when the plan asks for it
    bool alpha = false;           // alpha kept: only for scenes that are not opaque
    // Pixels read from the framebuffer: those the draws since the last
    // clear may have touched. The others hold the clear value and are
    // written as such, not read.
    std::size_t pixels_read = 0;
    double compress_seconds = 0;  // encoding the output frame for peers elsewhere
    std::size_t bytes_sent = 0;   // encoded bytes sent to them

    // assemble
    double wait_seconds = 0;  // waiting for input frames before it could start
};

}  // namespace tessera::render
