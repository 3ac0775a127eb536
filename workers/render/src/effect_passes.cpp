#include "effect_passes.hpp"

#include <spdlog/spdlog.h>
#include <vtkCameraPass.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkOpenGLState.h>
#include <vtkRenderPassCollection.h>
#include <vtkRenderState.h>
#include <vtkSequencePass.h>
#include <vtkShadowMapBakerPass.h>
#include <vtkShadowMapPass.h>
#include <vtk_glew.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace tessera::render {

// A pass that runs another and counts how often it did.
class CountedPass final : public vtkRenderPass {
public:
    static CountedPass* New();

    void Render(const vtkRenderState* s) override {
        ++runs;
        inner->Render(s);
        this->NumberOfRenderedProps = inner->GetNumberOfRenderedProps();
    }
    void ReleaseGraphicsResources(vtkWindow* w) override { inner->ReleaseGraphicsResources(w); }

    vtkSmartPointer<vtkRenderPass> inner;
    int runs = 0;

    // clang-format off
    vtkTypeMacro(CountedPass, vtkRenderPass)

protected:
    CountedPass() = default;
    // clang-format on
};

vtkStandardNewMacro(CountedPass);

// Bakes shadow maps with the renderer's viewport made square for the
// while. VTK 9.1's baker draws each map into a square framebuffer through
// a light camera whose projection takes the renderer's aspect, while the
// shadow pass reads the map with a projection of aspect 1: in any window
// that is not square the map came out stretched, and lit surfaces facing
// away from the light's axis fell into the shadow of their own stretched
// silhouette (half of a lone sphere's lit side at 4:3).
class SquareBakePass final : public vtkRenderPass {
public:
    static SquareBakePass* New();

    void Render(const vtkRenderState* s) override {
        vtkRenderer* r = s->GetRenderer();
        double v[4];
        r->GetViewport(v);
        const int* size = r->GetRenderWindow()->GetSize();
        const double w = (v[2] - v[0]) * size[0], h = (v[3] - v[1]) * size[1];
        const double side = std::min(w, h);
        r->SetViewport(v[0], v[1], v[0] + side / size[0], v[1] + side / size[1]);
        inner->Render(s);
        r->SetViewport(v);
        this->NumberOfRenderedProps = inner->GetNumberOfRenderedProps();
    }
    void ReleaseGraphicsResources(vtkWindow* w) override { inner->ReleaseGraphicsResources(w); }

    vtkSmartPointer<vtkRenderPass> inner;

    // clang-format off
    vtkTypeMacro(SquareBakePass, vtkRenderPass)

protected:
    SquareBakePass() = default;
    // clang-format on
};

vtkStandardNewMacro(SquareBakePass);

// Draws the props of the render state but those that only cast shadows.
// The shadow map baker takes every visible prop of the renderer as a
// caster, so they stay visible; a prop hidden from the renderer for the
// draw was not baked into every map (measured: a DB range's frame then
// differed from the whole scene's on 0.4 % of the pixels, by up to 99
// levels).
class ReceiverPass final : public vtkRenderPass {
public:
    static ReceiverPass* New();

    void Render(const vtkRenderState* s) override {
        std::vector<vtkProp*> drawn;
        drawn.reserve(std::size_t(s->GetPropArrayCount()));
        for (int i = 0; i < s->GetPropArrayCount(); ++i) {
            vtkProp* p = s->GetPropArray()[i];
            if (std::find(casters.begin(), casters.end(), p) == casters.end()) drawn.push_back(p);
        }
        vtkRenderState receivers(s->GetRenderer());
        receivers.SetPropArrayAndCount(drawn.data(), int(drawn.size()));
        receivers.SetFrameBuffer(s->GetFrameBuffer());
        receivers.SetRequiredKeys(s->GetRequiredKeys());
        inner->Render(&receivers);
        this->NumberOfRenderedProps = inner->GetNumberOfRenderedProps();
    }
    void ReleaseGraphicsResources(vtkWindow* w) override { inner->ReleaseGraphicsResources(w); }

    vtkSmartPointer<vtkRenderPass> inner;
    std::vector<vtkProp*> casters;

    // clang-format off
    vtkTypeMacro(ReceiverPass, vtkRenderPass)

protected:
    ReceiverPass() = default;
    // clang-format on
};

vtkStandardNewMacro(ReceiverPass);

namespace {

vtkSmartPointer<CountedPass> counted(vtkRenderPass* pass) {
    auto c = vtkSmartPointer<CountedPass>::New();
    c->inner = pass;
    return c;
}

}  // namespace

EffectPasses::EffectPasses(const Scene& scene, vtkRenderWindow* window, vtkRenderer* renderer)
    : window_(window), renderer_(renderer) {
    const EffectMask e = scene.effects;
    const EffectParameters& p = scene.effect;
    // VTK 9.1 defaults to 8x multisampling, which triples draw time on
    // llvmpipe and makes readback resolve first.
    samples_ = e.has(Effect::anti_aliasing) ? p.anti_aliasing.samples : 0;
    window->SetMultiSamples(samples_);

    const bool translucent_meshes =
        e.has(Effect::transparency) && std::any_of(scene.meshes.begin(), scene.meshes.end(),
                                                   [](const Mesh& m) { return m.opacity < 1; });
    peeling_ = translucent_meshes;
    renderer->SetUseDepthPeeling(translucent_meshes);
    renderer->SetMaximumNumberOfPeels(p.transparency.peels);
    renderer->SetOcclusionRatio(p.transparency.occlusion_ratio);

    if (!e.has(Effect::shadows)) return;

    // The opaque meshes lit through shadow maps (parse_scene refuses
    // shadows with anything else), in place of VTK's default passes.
    vtkNew<vtkShadowMapPass> shadow_map;
    shadow_map->GetShadowMapBakerPass()->SetResolution(unsigned(p.shadows.map_size));
    vtkNew<vtkRenderPassCollection> steps;
    auto square = vtkSmartPointer<SquareBakePass>::New();
    baker_ = shadow_map->GetShadowMapBakerPass();
    square->inner = baker_;
    shadows_ = counted(square);
    steps->AddItem(shadows_);
    receivers_ = vtkSmartPointer<ReceiverPass>::New();
    receivers_->inner = shadow_map;
    steps->AddItem(receivers_);
    geometry_ = shadow_map;
    vtkNew<vtkSequencePass> sequence;
    sequence->SetPasses(steps);
    auto camera = vtkSmartPointer<vtkCameraPass>::New();
    camera->SetDelegatePass(sequence);
    chain_ = camera;
    renderer->SetPass(camera);
}

void EffectPasses::use(bool effects) {
    if (effects == used_) return;
    used_ = effects;
    renderer_->SetPass(effects ? chain_.Get() : nullptr);
    renderer_->SetUseDepthPeeling(effects && peeling_);
}

EffectPasses::~EffectPasses() = default;

bool EffectPasses::bakes_shadows() const { return receivers_ && used_; }

void EffectPasses::cast_only(std::vector<vtkProp*> props) {
    if (!receivers_) {
        if (!props.empty()) throw std::logic_error("casters given to a scene without shadows");
        return;
    }
    receivers_->casters = std::move(props);
}

void EffectPasses::start() {
    if (shadows_) shadows_->runs = 0;
}

int EffectPasses::drawn_samples() const {
    if (window_->GetMultiSamples() == 0) return 0;
    auto* gl = vtkOpenGLRenderWindow::SafeDownCast(window_);
    vtkOpenGLState* state = gl->GetState();
    state->PushFramebufferBindings();
    gl->GetRenderFramebuffer()->Bind();
    GLint samples = 0;
    glGetIntegerv(GL_SAMPLES, &samples);
    state->PopFramebufferBindings();
    return samples;
}

void EffectPasses::record(TaskStatistics& stats) {
    // Passes that process images count no props of their own.
    stats.pieces_drawn = std::size_t(geometry_ ? geometry_->GetNumberOfRenderedProps()
                                               : renderer_->GetNumberOfPropsRendered());
    if (!drawn_samples_) {
        // The framebuffer's samples are fixed for the window's life: asked
        // of the GL once, after the first render made it.
        drawn_samples_ = drawn_samples();
        if (*drawn_samples_ != samples_) {
            // The GL may draw more samples than asked (llvmpipe draws 4 for
            // 2) or fewer (its most), which a scene cannot know.
            spdlog::warn(
                "window {}: the scene asks for {} samples of anti_aliasing; the GL draws {}",
                window_->GetWindowName(), samples_, *drawn_samples_);
        }
    }
    stats.samples = *drawn_samples_;
    stats.depth_peeling = renderer_->GetLastRenderingUsedDepthPeeling();
    // A baker that ran without a light to bake for made no shadow map.
    stats.shadows = shadows_ && shadows_->runs > 0 && baker_->GetHasShadows();
}

}  // namespace tessera::render
