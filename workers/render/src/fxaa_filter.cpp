#include "fxaa_filter.hpp"

#include <vtkFXAAOptions.h>
#include <vtkOpenGLFXAAFilter.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkOpenGLRenderer.h>
#include <vtkOpenGLState.h>
#include <vtkTextureObject.h>
#include <vtk_glew.h>

#include <stdexcept>
#include <string>

#include "tessera/composite/roi.hpp"

namespace tessera::render {

FxaaFilter::FxaaFilter(const EffectParameters::Fxaa& p, vtkOpenGLRenderWindow* window,
                       vtkRenderer* renderer)
    : window_(window), renderer_(renderer) {
    vtkNew<vtkFXAAOptions> options;
    options->SetRelativeContrastThreshold(float(p.relative_contrast_threshold));
    options->SetHardContrastThreshold(float(p.hard_contrast_threshold));
    options->SetSubpixelBlendLimit(float(p.subpixel_blend_limit));
    options->SetSubpixelContrastThreshold(float(p.subpixel_contrast_threshold));
    options->SetEndpointSearchIterations(p.endpoint_search_iterations);
    filter_->UpdateConfiguration(options);
    pixels_->SetContext(window);
    framebuffer_->SetContext(window);
}

FxaaFilter::~FxaaFilter() = default;

void FxaaFilter::apply(composite::Image& frame) {
    if (frame.color_format != composite::ColorFormat::rgba8) {
        throw std::invalid_argument("FXAA: the frame's color is not rgba8");
    }
    const int w = frame.viewport.w, h = frame.viewport.h;
    if (w <= 0 || h <= 0) return;
    vtkOpenGLState* state = window_->GetState();
    state->PushFramebufferBindings();
    // The frame as a texture the filter's framebuffer draws into; VTK's
    // filter copies it to its own input texture and draws the result back.
    if (!pixels_->Create2DFromRaw(unsigned(w), unsigned(h), 4, VTK_UNSIGNED_CHAR,
                                  frame.color.data())) {
        state->PopFramebufferBindings();
        throw std::runtime_error("FXAA: the GL refused a " + std::to_string(w) + "x" +
                                 std::to_string(h) + " texture");
    }
    framebuffer_->Bind();
    framebuffer_->AddColorAttachment(0, pixels_);
    framebuffer_->ActivateDrawBuffers(1);
    framebuffer_->ActivateReadBuffer(0);
    state->vtkglViewport(0, 0, w, h);
    state->vtkglScissor(0, 0, w, h);

    // The filter reads the region it filters from the renderer's viewport
    // in the window: the frame's size, at the window's origin.
    double viewport[4];
    renderer_->GetViewport(viewport);
    const int* size = window_->GetSize();
    renderer_->SetViewport(0, 0, double(w) / size[0], double(h) / size[1]);
    filter_->Execute(vtkOpenGLRenderer::SafeDownCast(renderer_));
    renderer_->SetViewport(viewport);

    state->vtkglPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, frame.color.data());
    framebuffer_->RemoveColorAttachment(0);
    state->PopFramebufferBindings();
    composite::update_roi(frame);
}

void FxaaFilter::release() {
    filter_->ReleaseGraphicsResources();
    framebuffer_->ReleaseGraphicsResources(window_);
    pixels_->ReleaseGraphicsResources(window_);
}

}  // namespace tessera::render
