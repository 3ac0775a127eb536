// What a Window is made of, one implementation per kind of backend: VTK on a
// GL context (vtk_window.cpp) or a CPU framebuffer (synthetic_window.cpp).
// Window checks a task against the window and times it; the implementation
// only does it.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "tessera/composite/roi.hpp"
#include "tessera/render/window.hpp"

namespace tessera::render {

// Whether a clear of `outer` clears every pixel of `inner`: the region a
// window's draws touched is gone only when a clear covers it.
inline bool covers(const core::PixelViewport& outer, const core::PixelViewport& inner) {
    return inner.empty() || composite::intersect(outer, inner) == inner;
}

struct Window::Impl {
    Impl(core::PixelViewport window_size, composite::ClearValue scene_clear,
         core::ColorFormat color_planes)
        : size(window_size), clear_value(scene_clear), planes(color_planes) {}
    virtual ~Impl() = default;
    Impl(const Impl&) = delete;
    Impl& operator=(const Impl&) = delete;

    // Remembers what to clear; the pixels change when they are next drawn
    // or read, so that a draw equal to the last one may keep its picture.
    virtual void clear(const core::PlanTask& task) = 0;
    virtual void draw(const core::PlanTask& task, TaskStatistics& stats) = 0;
    // Reads the task's pixels into `into`, which Window has given the
    // task's shape: the buffers the plan names, sized, in destination
    // coordinates, its region of interest where they may hold pixels other
    // than the clear value. Every pixel ends as the window's, and the
    // region of interest is set.
    virtual void readback(const core::PlanTask& task, TaskStatistics& stats,
                          composite::Image& into) = 0;
    // Window::capture, replace and show, their arguments already checked;
    // capture fills `into` as readback does.
    virtual void capture(core::PixelViewport pixel_viewport, composite::Image& into) = 0;
    virtual void replace(core::PixelViewport pixel_viewport, const composite::Image& image) = 0;
    // Window::replace of an image the implementation may keep; copied in
    // unless it says otherwise.
    virtual void replace_shared(core::PixelViewport pixel_viewport,
                                std::shared_ptr<const composite::Image> image) {
        replace(pixel_viewport, *image);
    }
    virtual void show(const composite::Image& image) = 0;
    virtual bool finish(composite::Image&) { return false; }
    virtual void set_quality(const std::optional<InteractiveQuality>&) {}
    virtual Backend backend() const = 0;

    const core::PixelViewport size;  // x, y = 0
    const composite::ClearValue clear_value;
    const core::ColorFormat planes;
};

std::unique_ptr<Window::Impl> make_vtk_window(Backend backend, core::PixelViewport size,
                                              std::shared_ptr<const SceneData> scene,
                                              const std::string& name, core::ColorFormat planes);
std::unique_ptr<Window::Impl> make_synthetic_window(core::PixelViewport size, const Scene& scene,
                                                    core::ColorFormat planes);

// The clear value of a scene's frames, the same for every backend: the
// background for opaque scenes, transparent black (the identity of "over")
// otherwise.
composite::ClearValue scene_clear_value(const Scene& scene);

}  // namespace tessera::render
