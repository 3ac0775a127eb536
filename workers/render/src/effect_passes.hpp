// The VTK render passes of a scene's effects, set up on a window's
// renderer: only those the scene lists. A scene without shadows renders
// through VTK's default passes, with no pass, framebuffer or texture of
// theirs; multisampling and depth peeling are the renderer's own. Ambient
// occlusion and FXAA work on the composited frame instead (Pipeline,
// Window::finish).
//
// Each pass of an effect is counted as it runs, so what a draw reports is
// what VTK did, not what the scene asked for.
#pragma once

#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>

#include <optional>
#include <vector>

#include "tessera/render/scene.hpp"
#include "tessera/render/task_statistics.hpp"

class vtkProp;
class vtkShadowMapBakerPass;

namespace tessera::render {

class CountedPass;
class ReceiverPass;

class EffectPasses {
public:
    // Sets up `renderer` for the scene's shadows and depth peeling;
    // `window` is set to the scene's multisamples, which must be done
    // before VTK initializes it.
    EffectPasses(const Scene& scene, vtkRenderWindow* window, vtkRenderer* renderer);
    ~EffectPasses();
    EffectPasses(const EffectPasses&) = delete;
    EffectPasses& operator=(const EffectPasses&) = delete;

    // Whether the renders from now on draw the effects' passes and depth
    // peeling (on at first), or VTK's default passes alone.
    void use(bool effects);
    // Whether the renders from now on bake shadow maps.
    bool bakes_shadows() const;
    // Props of the renderer that the shadow maps of the renders from now on
    // take as casters but that are not drawn: the rest of the scene, for a
    // draw of one range of it, so that its maps are the whole scene's. None
    // for a scene without shadows.
    void cast_only(std::vector<vtkProp*> props);
    // Call before a render: the counts start again.
    void start();
    // What the render since start() ran, read from VTK and the counts,
    // with the props it drew.
    void record(TaskStatistics& stats);

private:
    // The samples of VTK's render framebuffer, as the GL made it.
    int drawn_samples() const;

    vtkRenderWindow* window_;
    vtkRenderer* renderer_;
    int samples_ = 0;                   // as the scene asks
    std::optional<int> drawn_samples_;  // as the GL made them, once it has
    vtkSmartPointer<CountedPass> shadows_;
    vtkSmartPointer<ReceiverPass> receivers_;  // draws the meshes through the shadow maps
    vtkShadowMapBakerPass* baker_ = nullptr;  // the shadow map pass's own
    // The pass that draws the props, where the chain replaces VTK's own.
    vtkSmartPointer<vtkRenderPass> geometry_;
    // The shadows' chain (none without them), and whether the renderer's
    // own depth peeling is asked for.
    vtkSmartPointer<vtkRenderPass> chain_;
    bool peeling_ = false;
    bool used_ = true;
};

}  // namespace tessera::render
