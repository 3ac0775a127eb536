#include "gl_color.hpp"

#include <vtkFloatArray.h>
#include <vtkNew.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkOpenGLState.h>
#include <vtkTextureObject.h>
#include <vtkUnsignedCharArray.h>

#include <stdexcept>
#include <string>
#include <type_traits>

namespace tessera::render {

// VTK makes its render framebuffer with 8-bit color at the window's first
// start and only resizes it after that: it is made now, and its color
// replaced. VTK resolves multisampled pixels through a framebuffer of
// 8-bit color of its own, which no float planes can reach.
void use_float_color(vtkOpenGLRenderWindow* window, core::PixelViewport size,
                     composite::ColorFormat planes) {
    const std::string name = window->GetWindowName() ? window->GetWindowName() : "";
    if (window->GetMultiSamples() > 0) {
        throw std::invalid_argument("window " + name + ": " + composite::to_string(planes) +
                                    " color planes with the scene's multisampled anti_aliasing, "
                                    "which VTK resolves through 8 bits; use fxaa instead");
    }
    window->Start();
    vtkOpenGLFramebufferObject* framebuffer = window->GetRenderFramebuffer();
    vtkOpenGLState* state = window->GetState();
    state->PushFramebufferBindings();
    framebuffer->Bind();
    vtkNew<vtkTextureObject> color;
    color->SetContext(window);
    color->SetWrapS(vtkTextureObject::Repeat);
    color->SetWrapT(vtkTextureObject::Repeat);
    color->SetMinificationFilter(vtkTextureObject::Nearest);
    color->SetMagnificationFilter(vtkTextureObject::Nearest);
    color->Allocate2D(unsigned(size.w), unsigned(size.h), 4, VTK_FLOAT);
    framebuffer->AddColorAttachment(0, color);
    framebuffer->ActivateDrawBuffer(0);
    framebuffer->ActivateReadBuffer(0);
    const char* problem = nullptr;
    const bool complete = vtkOpenGLFramebufferObject::GetFrameBufferStatus(
        vtkOpenGLFramebufferObject::GetBothMode(), problem);
    state->PopFramebufferBindings();
    if (!complete) {
        throw std::runtime_error("window " + name +
                                 ": the GL makes no framebuffer of float color (" +
                                 (problem ? problem : "incomplete") + ")");
    }
}

namespace {

// The GL reads `rows` straight into `out`: an array of the right size, lent
// the memory, is not resized by VTK.
template <class Array, class T>
void read_rows(vtkOpenGLRenderWindow* window, core::PixelViewport rows, T* out, bool opaque,
               T opaque_alpha) {
    const std::size_t values = std::size_t(rows.area()) * 4;
    vtkNew<Array> rgba;
    rgba->SetNumberOfComponents(4);
    rgba->SetArray(out, vtkIdType(values), 1);
    const int x1 = rows.x + rows.w - 1, y1 = rows.y + rows.h - 1;
    if constexpr (std::is_same_v<T, float>) {
        window->GetRGBAPixelData(rows.x, rows.y, x1, y1, 0, rgba);
    } else {
        window->GetRGBACharPixelData(rows.x, rows.y, x1, y1, 0, rgba);
    }
    if (opaque) {
        for (std::size_t i = 3; i < values; i += 4) out[i] = opaque_alpha;
    }
}

}  // namespace

// rgba8 of 8-bit planes and rgba32f are read as the GL gives them; rgba16f,
// and rgba8 of float planes, through floats: llvmpipe converts floats to
// 8 bits as it reads several times slower than the read of the floats and
// the conversion here take together.
void read_color(vtkOpenGLRenderWindow* window, core::PixelViewport rows, bool opaque,
                bool float_planes, composite::Image& image, std::size_t first,
                std::vector<float>& floats) {
    const bool through_floats =
        image.color_format == composite::ColorFormat::rgba16f ||
        (float_planes && image.color_format == composite::ColorFormat::rgba8);
    if (through_floats) {
        const std::size_t pixels = std::size_t(rows.area());
        floats.resize(pixels * 4);
        read_rows<vtkFloatArray>(window, rows, floats.data(), opaque, 1.f);
        composite::convert_pixels(
            reinterpret_cast<const std::uint8_t*>(floats.data()), composite::ColorFormat::rgba32f,
            image.color.data() + first * composite::bytes_per_pixel(image.color_format),
            image.color_format, pixels);
        return;
    }
    switch (image.color_format) {
        case composite::ColorFormat::rgba8:
            read_rows<vtkUnsignedCharArray>(window, rows, image.color.data() + first * 4, opaque,
                                            std::uint8_t{255});
            return;
        case composite::ColorFormat::rgba32f:
            read_rows<vtkFloatArray>(window, rows,
                                     reinterpret_cast<float*>(image.color.data() + first * 16),
                                     opaque, 1.f);
            return;
        case composite::ColorFormat::rgba16f:
        case composite::ColorFormat::none:
            break;
    }
    throw std::invalid_argument("read_color: an image without color");
}

}  // namespace tessera::render
