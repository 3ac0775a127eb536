// FXAA on a finished frame: VTK's FXAA filter run on a destination's
// composited pixels, in a framebuffer of the window's context, rather than
// on each tile or range as it is drawn. A filter that reads each pixel's
// neighbours cannot be exact on a part of the frame, which lacks those
// across its border; on the composited frame every compound filters the
// very pixels one window would.
#pragma once

#include <vtkNew.h>

#include "tessera/composite/image.hpp"
#include "tessera/render/scene.hpp"

class vtkOpenGLFXAAFilter;
class vtkOpenGLFramebufferObject;
class vtkOpenGLRenderWindow;
class vtkRenderer;
class vtkTextureObject;

namespace tessera::render {

class FxaaFilter {
public:
    // `renderer` is the window's: VTK's filter takes the viewport it
    // filters from a renderer, which apply() sets for the while.
    FxaaFilter(const EffectParameters::Fxaa& parameters, vtkOpenGLRenderWindow* window,
               vtkRenderer* renderer);
    ~FxaaFilter();
    FxaaFilter(const FxaaFilter&) = delete;
    FxaaFilter& operator=(const FxaaFilter&) = delete;

    // Filters an opaque rgba8 frame in place, on the window's context,
    // which must be current; its region of interest is found again.
    void apply(composite::Image& frame);
    // Frees the GL objects while the context is still current.
    void release();

private:
    vtkOpenGLRenderWindow* window_;
    vtkRenderer* renderer_;
    vtkNew<vtkOpenGLFXAAFilter> filter_;
    vtkNew<vtkOpenGLFramebufferObject> framebuffer_;
    vtkNew<vtkTextureObject> pixels_;
};

}  // namespace tessera::render
