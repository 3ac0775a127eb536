// Window: the checks and timing every backend shares, around the
// implementation of its kind (window_impl.hpp).
#include "tessera/render/window.hpp"

#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "window_impl.hpp"

namespace tessera::render {
namespace {

using core::PixelViewport;
using core::PlanTask;
using core::TaskKind;

bool inside(const PixelViewport& inner, const PixelViewport& outer) {
    return !inner.empty() && inner.x >= outer.x && inner.y >= outer.y &&
           inner.x + inner.w <= outer.x + outer.w && inner.y + inner.h <= outer.y + outer.h;
}

std::string describe(const PixelViewport& v) {
    return "[" + std::to_string(v.x) + " " + std::to_string(v.y) + " " + std::to_string(v.w) + " " +
           std::to_string(v.h) + "]";
}

}  // namespace

composite::ClearValue scene_clear_value(const Scene& scene) {
    composite::ClearValue value;
    if (scene.opaque()) {
        const auto& b = scene.background;
        value.color = {float(b[0]), float(b[1]), float(b[2]), 1.f};
    }
    return value;
}

Window::Window(Backend backend, core::PixelViewport size, std::shared_ptr<const SceneData> scene,
               const std::string& name, core::ColorFormat planes) {
    if (!scene) throw std::invalid_argument("window " + name + ": no scene");
    if (planes == core::ColorFormat::none) {
        throw std::invalid_argument("window " + name +
                                    ": color planes none, expected rgba8, rgba16f or rgba32f");
    }
    impl_ = backend == Backend::synthetic
                ? make_synthetic_window(size, scene->scene(), planes)
                : make_vtk_window(backend, size, std::move(scene), name, planes);
}

Window::~Window() = default;

namespace {

ImageShape read_shape(PixelViewport pixel_viewport, PixelViewport destination,
                      composite::ColorFormat color, bool depth,
                      const composite::ClearValue& clear) {
    return {
        {destination.x, destination.y, pixel_viewport.w, pixel_viewport.h}, color, depth, clear};
}

// `into`, or new buffers where it is empty: an image of `shape`, whose
// region of interest says where its pixels may differ from its clear
// value.
composite::Image read_into(const ImageShape& shape, composite::Image into, const char* where) {
    if (into.color.empty() && into.depth.empty() &&
        into.color_format == composite::ColorFormat::none) {
        return composite::make_image(shape.viewport, shape.color_format, shape.depth, shape.clear);
    }
    if (!shape.fits(into)) {
        throw std::invalid_argument(
            std::string(where) + ": the image to read into is " + describe(into.viewport) +
            " with " + std::to_string(into.color.size()) + " color bytes and " +
            std::to_string(into.depth.size()) + " depth values, not " + describe(shape.viewport) +
            " with " + std::to_string(shape.color_bytes()) + " and " +
            std::to_string(shape.depth_values()));
    }
    // Its region of interest says where its pixels may differ from its
    // clear value; from another clear value, any of them may.
    if (into.clear != shape.clear) into.roi = {0, 0, into.viewport.w, into.viewport.h};
    into.clear = shape.clear;
    into.premultiplied = true;
    return into;
}

}  // namespace

ImageShape Window::shape_of(const PlanTask& readback) const {
    const bool color = readback.buffers.has(core::Buffer::color);
    if (color && readback.color_format == core::ColorFormat::none) {
        throw std::invalid_argument("window readback of \"" + readback.output_frame +
                                    "\": color in format none");
    }
    return read_shape(readback.pixel_viewport, readback.destination_viewport,
                      color ? readback.color_format : core::ColorFormat::none,
                      readback.buffers.has(core::Buffer::depth), impl_->clear_value);
}

ImageShape Window::capture_shape(PixelViewport pixel_viewport, PixelViewport destination_viewport,
                                 bool depth, composite::ColorFormat color) const {
    if (color == composite::ColorFormat::none) {
        throw std::invalid_argument("window capture: color in format none");
    }
    return read_shape(pixel_viewport, destination_viewport, color, depth, impl_->clear_value);
}

std::optional<composite::Image> Window::execute(const PlanTask& task, TaskStatistics& stats,
                                                composite::Image into) {
    const auto start = std::chrono::steady_clock::now();
    stats.kind = task.kind;
    stats.eye = task.eye;
    stats.range = task.range;
    stats.pixel_viewport = task.pixel_viewport;
    stats.compound = task.compound;
    if (task.kind == TaskKind::assemble) {
        throw std::invalid_argument("window: an assemble task is for the compositor, not a window");
    }
    if (!inside(task.pixel_viewport, impl_->size)) {
        throw std::invalid_argument("window: task pixel viewport " + describe(task.pixel_viewport) +
                                    " is not inside the window " + describe(impl_->size));
    }
    std::optional<composite::Image> image;
    switch (task.kind) {
        case TaskKind::clear:
            impl_->clear(task);
            break;
        case TaskKind::draw:
            impl_->draw(task, stats);
            break;
        case TaskKind::readback:
            image = read_into(shape_of(task), std::move(into), "window readback");
            impl_->readback(task, stats, *image);
            break;
        case TaskKind::assemble:
            break;
    }
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return image;
}

composite::Image Window::capture(PixelViewport pixel_viewport, PixelViewport destination_viewport,
                                 bool depth, composite::ColorFormat color, composite::Image into) {
    if (!inside(pixel_viewport, impl_->size)) {
        throw std::invalid_argument("window capture: " + describe(pixel_viewport) +
                                    " is not inside the window " + describe(impl_->size));
    }
    composite::Image image =
        read_into(capture_shape(pixel_viewport, destination_viewport, depth, color),
                  std::move(into), "window capture");
    impl_->capture(pixel_viewport, image);
    return image;
}

namespace {

void check_replace(PixelViewport pixel_viewport, const composite::Image& image,
                   const PixelViewport& window) {
    if (!inside(pixel_viewport, window) || image.viewport.w != pixel_viewport.w ||
        image.viewport.h != pixel_viewport.h || !image.has_color()) {
        throw std::invalid_argument("window replace: expected an image with color of " +
                                    describe(pixel_viewport) + " inside the window " +
                                    describe(window) + ", got " + describe(image.viewport) +
                                    " in " + composite::to_string(image.color_format));
    }
}

}  // namespace

void Window::set_quality(const std::optional<InteractiveQuality>& interactive) {
    if (interactive && !(interactive->sample_distance_scale >= 1)) {
        throw std::invalid_argument("window quality: expected a sample distance scale >= 1, got " +
                                    std::to_string(interactive->sample_distance_scale));
    }
    impl_->set_quality(interactive);
}

void Window::replace(PixelViewport pixel_viewport, const composite::Image& image) {
    check_replace(pixel_viewport, image, impl_->size);
    impl_->replace(pixel_viewport, image);
}

void Window::replace(PixelViewport pixel_viewport, std::shared_ptr<const composite::Image> image) {
    if (!image) throw std::invalid_argument("window replace: no image");
    check_replace(pixel_viewport, *image, impl_->size);
    impl_->replace_shared(pixel_viewport, std::move(image));
}

void Window::show(const composite::Image& image) {
    if (image.color_format != composite::ColorFormat::rgba8 || image.viewport.w != impl_->size.w ||
        image.viewport.h != impl_->size.h) {
        throw std::invalid_argument("window show: expected an rgba8 image of the window's size " +
                                    describe(impl_->size) + ", got " + describe(image.viewport));
    }
    impl_->show(image);
}

bool Window::finish(composite::Image& frame) {
    if (frame.color_format != composite::ColorFormat::rgba8 ||
        !inside(frame.viewport, impl_->size)) {
        throw std::invalid_argument("window finish: expected an rgba8 frame the window holds " +
                                    describe(impl_->size) + ", got " + describe(frame.viewport));
    }
    return impl_->finish(frame);
}

composite::ClearValue Window::clear_value() const { return impl_->clear_value; }

Backend Window::backend() const { return impl_->backend(); }

core::ColorFormat Window::planes() const { return impl_->planes; }

}  // namespace tessera::render
