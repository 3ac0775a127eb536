// A window of a plan on its pipe's thread: a context of the chosen backend,
// VTK's generic render window on top, and the scene instantiated in it; or,
// for the synthetic backend, a CPU framebuffer that draws fill with a
// pattern of the destination coordinates, view matrix and data range.
// Executes a channel's clear, draw and readback tasks exactly as planned:
// the plan's frustum as an explicit projection, the plan's view matrix, the
// plan's data range, and only the buffers the plan names.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "tessera/composite/image.hpp"
#include "tessera/core/frame_plan.hpp"
#include "tessera/render/context.hpp"
#include "tessera/render/image_pool.hpp"
#include "tessera/render/interactive_quality.hpp"
#include "tessera/render/scene_data.hpp"
#include "tessera/render/task_statistics.hpp"

namespace tessera::render {

class Window {
public:
    // Creates the context and makes it current on the calling thread, which
    // from then on is the only one that may use this window. A synthetic
    // window creates no context. `planes` is what draws accumulate in
    // (core::ChannelPlan::planes_color): a GL window with float planes
    // draws into float color; the synthetic window's draws are 8-bit
    // patterns, kept in 8 bits whatever the planes.
    Window(Backend backend, core::PixelViewport size, std::shared_ptr<const SceneData> scene,
           const std::string& name, core::ColorFormat planes = core::ColorFormat::rgba8);
    ~Window();
    Window(const Window&) = delete;
    Window& operator=(const Window&) = delete;

    // Runs one clear, draw or readback task (std::invalid_argument for an
    // assemble task, or a viewport outside the window). A readback returns
    // its image, in destination-channel coordinates, premultiplied color in
    // the task's color format with float depth when the task's buffers
    // name depth. It reads into
    // `into` when given, an image of the readback's shape (shape_of) whose
    // buffers were used before (ImagePool::take) or are lent for sending,
    // instead of buffers allocated and zeroed for it; another shape is
    // std::invalid_argument.
    std::optional<composite::Image> execute(const core::PlanTask& task, TaskStatistics& stats,
                                            composite::Image into = {});
    // What a readback task returns: its place and buffers.
    ImageShape shape_of(const core::PlanTask& readback) const;

    // The window's pixels in `pixel_viewport` as an image placed at
    // `destination_viewport`, its color in `color`, with depth when asked:
    // what a readback of that region returns, assembled frames included.
    // `into` as for execute, of capture_shape.
    composite::Image capture(core::PixelViewport pixel_viewport,
                             core::PixelViewport destination_viewport, bool depth,
                             composite::ColorFormat color, composite::Image into = {});
    ImageShape capture_shape(core::PixelViewport pixel_viewport,
                             core::PixelViewport destination_viewport, bool depth,
                             composite::ColorFormat color) const;
    // Puts an assembled image (as capture returned it, then composited) back
    // into the window at `pixel_viewport`, for the readbacks that follow,
    // kept at the precision of the window's planes. The next clear or draw
    // discards it.
    void replace(core::PixelViewport pixel_viewport, const composite::Image& image);
    // The same for an image the window may keep rather than copy: the
    // synthetic window holds the reference until its next clear or draw and
    // reads those pixels from it meanwhile, GL windows copy it in.
    void replace(core::PixelViewport pixel_viewport, std::shared_ptr<const composite::Image> image);

    // The draws from now on: at an interactive quality, or at full quality
    // (none). The synthetic window's draws have nothing to lower.
    void set_quality(const std::optional<InteractiveQuality>& interactive);

    // Finishes a destination's composited frame, opaque rgba8 as it is
    // shown: runs the scene's effects that filter whole frames (FXAA), at
    // the quality of this frame's draws. Whether one ran; the synthetic
    // window has none.
    bool finish(composite::Image& frame);

    // Shows an assembled image in the window (on-screen destinations).
    void show(const composite::Image& image);

    // The clear value of this scene's frames: the background for opaque
    // scenes, transparent black (the identity of "over") otherwise.
    composite::ClearValue clear_value() const;

    Backend backend() const;
    core::ColorFormat planes() const;

    // One per kind of backend, VTK on GL or the synthetic CPU framebuffer;
    // see src/window_impl.hpp.
    struct Impl;

private:
    std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::render
