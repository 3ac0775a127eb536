// The color of a VTK window's render framebuffer: float planes where a
// plan asks for them, and reads of it in the format a frame is carried in.
// On the window's thread, its context current.
#pragma once

#include <cstddef>
#include <vector>

#include "tessera/composite/image.hpp"

class vtkOpenGLRenderWindow;

namespace tessera::render {

// Gives the window's render framebuffer float color of `size` in place of
// VTK's 8-bit color, so that draws blend without rounding. Throws
// std::invalid_argument for a multisampled window, std::runtime_error
// where the GL makes no framebuffer of float color.
void use_float_color(vtkOpenGLRenderWindow* window, core::PixelViewport size,
                     composite::ColorFormat planes);

// Reads `rows`, whole rows of the window, into `image` from its pixel
// `first` on, in the image's color format, from planes of float color or
// not; `floats` holds the floats of a converted read between calls. An
// opaque scene's alpha is written 1: its window has no alpha planes, and
// what the GL reads there is undefined.
void read_color(vtkOpenGLRenderWindow* window, core::PixelViewport rows, bool opaque,
                bool float_planes, composite::Image& image, std::size_t first,
                std::vector<float>& floats);

}  // namespace tessera::render
