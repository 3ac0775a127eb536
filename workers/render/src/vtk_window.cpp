// The GL backends' window: VTK's generic render window on a context of
// EGL, OSMesa or GLFW, the scene's props in it, and the plan's frusta,
// view matrices and ranges applied to them for each task.
#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkIdTypeArray.h>
#include <vtkImageData.h>
#include <vtkLight.h>
#include <vtkMath.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkTimerLog.h>
#include <vtkVolume.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <tuple>

#include "effect_passes.hpp"
#include "fxaa_filter.hpp"
#include "gl_color.hpp"
#include "scene_data_impl.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/core/frustum.hpp"
#include "tessera/core/matrix.hpp"
#include "tessera/render/mesh_partition.hpp"
#include "tessera/render/window.hpp"
#include "volume_slabs.hpp"
#include "window_impl.hpp"

namespace tessera::render {
namespace {

using core::PixelViewport;
using core::PlanTask;
using core::TaskKind;

// What makes two draws the same picture; the scene itself does not change
// within a window's life.
struct DrawKey {
    PixelViewport pixel_viewport;
    core::PlanFrustum frustum;
    core::Matrix4 view_matrix;
    core::Range range;
    std::optional<InteractiveQuality> quality;
    friend bool operator==(const DrawKey&, const DrawKey&) = default;
};

// VTK's generic render window on a context of a GL backend.
class VtkWindow final : public Window::Impl {
public:
    VtkWindow(std::unique_ptr<Context> gl, core::PixelViewport window_size,
              std::shared_ptr<const SceneData> data, const std::string& name,
              core::ColorFormat planes);
    ~VtkWindow() override;

    void clear(const PlanTask& task) override;
    void draw(const PlanTask& task, TaskStatistics& stats) override;
    void readback(const PlanTask& task, TaskStatistics& stats, composite::Image& into) override;
    void capture(PixelViewport pixel_viewport, composite::Image& into) override;
    void replace(PixelViewport pixel_viewport, const composite::Image& image) override;
    void show(const composite::Image& image) override;
    bool finish(composite::Image& frame) override;
    void set_quality(const std::optional<InteractiveQuality>& interactive) override {
        quality = interactive;
    }
    Backend backend() const override { return context->backend(); }

private:
    std::unique_ptr<Context> context;
    std::shared_ptr<const SceneData> scene;
    vtkNew<vtkGenericOpenGLRenderWindow> window;
    vtkNew<vtkRenderer> renderer;
    bool opaque = true;
    std::unique_ptr<EffectPasses> effects;
    std::unique_ptr<FxaaFilter> fxaa;  // only for scenes that list it

    // Props per (detail, mesh, first triangle, end): built on first use,
    // kept while the window lives.
    std::map<std::tuple<bool, std::size_t, std::size_t, std::size_t>, vtkSmartPointer<vtkActor>>
        pieces;
    VolumeSlabs volumes;
    // The draws' quality: interactive, or full (none).
    std::optional<InteractiveQuality> quality;

    bool clear_pending = false;
    PixelViewport clear_viewport;
    // Every pixel that may differ from the clear value lies in here: what
    // draws and assembled frames since the clears of it touched. All of the
    // window until the first clear, as the GL leaves it undefined.
    PixelViewport touched;
    // Assembled frames: compositing happens in memory, and later reads of
    // the window must see it. `assembled` is window-sized color in the
    // format of the GL's color (depth once an assembled frame has it), kept
    // for the window's life; what of it holds the window's pixels is
    // `replaced`, in the order put there, until the next clear or draw.
    // Everything else is read from the GL, which still holds what was drawn.
    struct Replaced {
        PixelViewport region;
        bool depth = false;
    };
    composite::Image assembled;
    std::vector<Replaced> replaced;
    // Float color read from the GL for an image converted from it, kept
    // between reads.
    std::vector<float> float_rows;
    std::optional<DrawKey> last_draw;

    static void on_make_current(vtkObject*, unsigned long, void* self, void*) {
        static_cast<VtkWindow*>(self)->context->make_current();
    }
    static void on_is_current(vtkObject*, unsigned long, void* self, void* answer) {
        *static_cast<bool*>(answer) = static_cast<VtkWindow*>(self)->context->is_current();
    }
    static void on_frame(vtkObject*, unsigned long, void* self, void*) {
        static_cast<VtkWindow*>(self)->context->present();
    }

    void bind() {
        if (!context->is_current()) context->make_current();
    }
    void setup(const std::string& name);
    // The format of the GL's color buffer, and of `assembled`.
    composite::ColorFormat held_format() const {
        return planes == composite::ColorFormat::rgba8 ? composite::ColorFormat::rgba8
                                                       : composite::ColorFormat::rgba32f;
    }
    vtkActor* piece(bool coarse, std::size_t mesh, const TriangleRun& run);
    void place_camera(const PlanTask& task);
    void read(PixelViewport pv, composite::Image& into, TaskStatistics* stats = nullptr);
    PixelViewport drawn_region(const PlanTask& task);
    // Writes what `replaced` holds of `pv` over `image`, read from the GL.
    void overlay_replaced(PixelViewport pv, composite::Image& image) const;
    void retire_assembled() { replaced.clear(); }
    void flush_clear();
};

// A clear that no draw followed, done before its pixels are read: a VTK
// renderer clears only when it renders.
void VtkWindow::flush_clear() {
    if (!clear_pending) return;
    renderer->RemoveAllViewProps();
    const double w = size.w, h = size.h;
    const PixelViewport& pv = clear_viewport;
    renderer->SetViewport(pv.x / w, pv.y / h, (pv.x + pv.w) / w, (pv.y + pv.h) / h);
    renderer->SetErase(true);
    window->Render();
    if (covers(pv, touched)) touched = {};
    clear_pending = false;
    last_draw.reset();
}

// Where the props the renderer holds for `task` can land: the footprint
// of their bounds, 2 pixels wider for multisampling. The shadows' pass
// chain draws through framebuffers of its own and writes the whole
// viewport back, its background not bit for bit the clear value (blue 76
// where the clear value has 77): all of the viewport is read then.
PixelViewport VtkWindow::drawn_region(const PlanTask& task) {
    if (renderer->GetPass()) return task.pixel_viewport;
    double b[6];
    renderer->ComputeVisiblePropBounds(b);
    if (!vtkMath::AreBoundsInitialized(b)) return {};
    return core::footprint({b[0], b[2], b[4]}, {b[1], b[3], b[5]}, task.frustum, task.view_matrix,
                           task.pixel_viewport, 2);
}

void VtkWindow::setup(const std::string& name) {
    const Scene& s = scene->scene();
    opaque = s.opaque();
    context->make_current();

    vtkNew<vtkCallbackCommand> make_current;
    make_current->SetCallback(&VtkWindow::on_make_current);
    make_current->SetClientData(this);
    window->AddObserver(vtkCommand::WindowMakeCurrentEvent, make_current);
    vtkNew<vtkCallbackCommand> is_current;
    is_current->SetCallback(&VtkWindow::on_is_current);
    is_current->SetClientData(this);
    window->AddObserver(vtkCommand::WindowIsCurrentEvent, is_current);
    vtkNew<vtkCallbackCommand> frame;
    frame->SetCallback(&VtkWindow::on_frame);
    frame->SetClientData(this);
    window->AddObserver(vtkCommand::WindowFrameEvent, frame);

    window->SetWindowName(name.c_str());
    window->SetSize(size.w, size.h);
    effects = std::make_unique<EffectPasses>(s, window, renderer);
    if (s.effects.has(Effect::fxaa)) {
        fxaa = std::make_unique<FxaaFilter>(s.effect.fxaa, window, renderer);
    }
    window->SetAlphaBitPlanes(opaque ? 0 : 1);
    window->SetIsDirect(true);
    window->SetSupportsOpenGL(true);
    window->SetReadyForRendering(true);
    // Off-screen windows have no framebuffer 0 worth a blit; the on-screen
    // one shows VTK's frame. Nor do they swap: VTK's frame would copy the
    // render framebuffer, color and depth, to the display one after every
    // render, which nothing reads (reads take the render framebuffer).
    if (context->backend() == Backend::glfw) {
        window->SetFrameBlitModeToBlitToHardware();
    } else {
        window->SetFrameBlitModeToNoBlit();
        window->SwapBuffersOff();
    }
    if (!window->InitializeFromCurrentContext()) {
        throw std::runtime_error("window " + name + ": VTK could not initialize OpenGL on the " +
                                 std::string(to_string(context->backend())) + " context");
    }
    window->AddRenderer(renderer);
    if (planes != composite::ColorFormat::rgba8) use_float_color(window, size, planes);

    renderer->AutomaticLightCreationOff();
    std::array<double, 3> background = opaque ? s.background : Color{0, 0, 0};
    renderer->SetBackground(background.data());
    renderer->SetBackgroundAlpha(opaque ? 1 : 0);
    if (s.effects.has(Effect::lighting) || s.effects.has(Effect::volume_shading)) {
        std::vector<Light> lights = s.lights;
        if (lights.empty()) lights.push_back(Light{});
        for (const Light& l : lights) {
            vtkNew<vtkLight> light;
            if (l.kind == Light::Kind::headlight) {
                light->SetLightTypeToHeadlight();
            } else {
                light->SetLightTypeToSceneLight();
                light->SetPosition(l.position.x, l.position.y, l.position.z);
                light->SetFocalPoint(0, 0, 0);
            }
            light->SetColor(l.color.data());
            light->SetIntensity(l.intensity);
            renderer->AddLight(light);
        }
    }
}

vtkActor* VtkWindow::piece(bool coarse, std::size_t mesh, const TriangleRun& run) {
    auto key = std::make_tuple(coarse, mesh, run.begin, run.end);
    if (auto it = pieces.find(key); it != pieces.end()) return it->second;
    const LoadedMesh& m = (coarse ? scene->impl().coarse : scene->impl().meshes)[mesh];
    // Points and normals are shared by every piece of every window; a VTK
    // window keeps one vertex buffer per array, so they upload once.
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->SetPoints(m.points->GetPoints());
    poly->GetPointData()->SetNormals(m.points->GetPointData()->GetNormals());
    vtkNew<vtkIdTypeArray> connectivity;
    connectivity->SetNumberOfValues(vtkIdType(run.size() * 3));
    std::memcpy(connectivity->GetPointer(0), &m.triangles[run.begin * 3],
                run.size() * 3 * sizeof(vtkIdType));
    vtkNew<vtkCellArray> cells;
    cells->SetData(3, connectivity);
    poly->SetPolys(cells);
    poly->GetBounds();

    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(poly);
    mapper->ScalarVisibilityOff();
    mapper->StaticOn();
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    vtkProperty* property = actor->GetProperty();
    Color color = m.description->color;
    property->SetColor(color.data());
    property->SetOpacity(m.description->opacity);
    const bool lighting = scene->scene().effects.has(Effect::lighting);
    property->SetLighting(lighting);
    if (!lighting) {
        property->SetAmbient(1);
        property->SetDiffuse(0);
        property->SetSpecular(0);
    }
    pieces.emplace(key, actor);
    return actor;
}

void VtkWindow::place_camera(const PlanTask& task) {
    const core::Matrix4 p = core::projection_matrix(task.frustum);
    vtkNew<vtkMatrix4x4> projection;
    for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) projection->SetElement(r, c, p[std::size_t(c * 4 + r)]);
    }
    vtkCamera* camera = renderer->GetActiveCamera();
    camera->SetExplicitProjectionTransformMatrix(projection);
    camera->UseExplicitProjectionTransformMatrixOn();
    camera->SetClippingRange(task.frustum.near, task.frustum.far);

    // The view matrix is rigid (rotation R, translation t): the eye sits at
    // -Rᵀt, looks along -R's third row, with R's second row up.
    const auto& v = task.view_matrix;
    auto row = [&](int r) {
        return std::array<double, 3>{v[std::size_t(r)], v[std::size_t(4 + r)],
                                     v[std::size_t(8 + r)]};
    };
    const auto x = row(0), y = row(1), z = row(2);
    const double t[3] = {v[12], v[13], v[14]};
    double eye[3];
    for (int a = 0; a < 3; ++a) {
        eye[a] = -(x[std::size_t(a)] * t[0] + y[std::size_t(a)] * t[1] + z[std::size_t(a)] * t[2]);
    }
    camera->SetPosition(eye);
    camera->SetFocalPoint(eye[0] - z[0], eye[1] - z[1], eye[2] - z[2]);
    camera->SetViewUp(y[0], y[1], y[2]);
}

void VtkWindow::clear(const PlanTask& task) {
    clear_pending = true;
    clear_viewport = task.pixel_viewport;
    retire_assembled();
}

void VtkWindow::draw(const PlanTask& task, TaskStatistics& stats) {
    bind();
    retire_assembled();
    const DrawKey key{task.pixel_viewport, task.frustum, task.view_matrix, task.range, quality};
    stats.interactive = quality.has_value();
    if (last_draw && *last_draw == key) {
        // The framebuffer still holds this very picture.
        stats.unchanged = true;
        clear_pending = false;
        return;
    }
    renderer->RemoveAllViewProps();
    effects->use(!quality || quality->effects);
    const auto& data = scene->impl();
    const bool coarse = quality && !data.coarse.empty();
    const auto& meshes = coarse ? data.coarse : data.meshes;
    // A range's shadows are cast by the whole scene: the other ranges'
    // pieces bake into its shadow maps but are not drawn.
    const bool casters = effects->bakes_shadows() && task.range.end > task.range.start &&
                         !(task.range.start <= 0 && task.range.end >= 1);
    std::vector<vtkProp*> cast_only;
    for (std::size_t m = 0; m < meshes.size(); ++m) {
        const std::size_t triangles = meshes[m].triangles.size() / 3;
        for (const TriangleRun& run : range_pieces(task.range, triangles, meshes[m].chunk)) {
            renderer->AddActor(piece(coarse, m, run));
            ++stats.pieces;
            stats.triangles += run.size();
        }
        if (!casters) continue;
        for (const core::Range other :
             {core::Range{0, task.range.start}, core::Range{task.range.end, 1}}) {
            if (other.end <= other.start) continue;
            for (const TriangleRun& run : range_pieces(other, triangles, meshes[m].chunk)) {
                vtkActor* actor = piece(coarse, m, run);
                renderer->AddActor(actor);
                cast_only.push_back(actor);
            }
        }
    }
    effects->cast_only(std::move(cast_only));
    for (std::size_t v = 0; v < data.volumes.size(); ++v) {
        if (task.range.end > task.range.start) {
            renderer->AddVolume(
                volumes.slab(v, task.range, quality ? quality->sample_distance_scale : 1));
            ++stats.pieces;
        }
    }
    place_camera(task);
    const double w = size.w, h = size.h;
    const PixelViewport& pv = task.pixel_viewport;
    renderer->SetViewport(pv.x / w, pv.y / h, (pv.x + pv.w) / w, (pv.y + pv.h) / h);
    // A draw without a clear task before it draws over what is there.
    renderer->SetErase(clear_pending);
    if (clear_pending && covers(pv, touched)) touched = {};
    touched = composite::unite(touched, drawn_region(task));
    effects->start();
    window->Render();
    effects->record(stats);
    stats.lighting = scene->scene().effects.has(Effect::lighting);
    clear_pending = false;
    last_draw = key;
}

// Only the rows of `pv` that hold touched pixels and no assembled frame
// covers whole are read from the GL (whole rows, which it writes straight
// into the image), and what assembled frames replaced is copied over them;
// every other pixel is written as the clear value.
void VtkWindow::read(PixelViewport pv, composite::Image& image, TaskStatistics* stats) {
    const bool color = image.has_color();
    const bool depth = image.has_depth();
    // Where the buffers may hold pixels other than the clear value.
    const PixelViewport dirty = image.roi;
    bind();
    flush_clear();
    const PixelViewport region = composite::intersect(touched, pv);
    const PixelViewport in_image{region.x - pv.x, region.y - pv.y, region.w, region.h};
    std::size_t read_pixels = 0;
    if (region.empty()) {
        // Nothing to read.
    } else {
        // Rows that an assembled frame as wide as the read holds, with the
        // buffers read, come from it alone: after a whole frame's
        // assemble the GL is not read at all.
        std::vector<bool> from_gl(std::size_t(region.h), true);
        for (const Replaced& r : replaced) {
            if (r.region.x > pv.x || r.region.x + r.region.w < pv.x + pv.w || (depth && !r.depth)) {
                continue;
            }
            const PixelViewport rows = composite::intersect(r.region, region);
            for (int y = rows.y; y < rows.y + rows.h; ++y) {
                from_gl[std::size_t(y - region.y)] = false;
            }
        }
        for (int y = 0; y < region.h;) {
            if (!from_gl[std::size_t(y)]) {
                ++y;
                continue;
            }
            int end = y;
            while (end < region.h && from_gl[std::size_t(end)]) ++end;
            const PixelViewport rows{pv.x, region.y + y, pv.w, end - y};
            const std::size_t first = std::size_t(in_image.y + y) * std::size_t(pv.w);
            if (color) {
                read_color(window, rows, opaque, planes != composite::ColorFormat::rgba8, image,
                           first, float_rows);
            }
            if (depth) {
                window->GetZbufferData(rows.x, rows.y, rows.x + rows.w - 1, rows.y + rows.h - 1,
                                       image.depth.data() + first);
            }
            y = end;
        }
        read_pixels = std::size_t(region.h) * std::size_t(pv.w);
        overlay_replaced(pv, image);
    }
    composite::update_roi(image, in_image);
    composite::clear_outside_roi(image, dirty);
    if (stats) stats->pixels_read = read_pixels;
}

void VtkWindow::overlay_replaced(PixelViewport pv, composite::Image& image) const {
    const std::size_t W = std::size_t(size.w);
    const std::size_t held = composite::bytes_per_pixel(assembled.color_format);
    const std::size_t bpp = composite::bytes_per_pixel(image.color_format);
    for (const Replaced& r : replaced) {
        const PixelViewport region = composite::intersect(r.region, pv);
        const std::size_t w = std::size_t(region.w);
        for (int row = 0; row < region.h; ++row) {
            const std::size_t from = std::size_t(region.y + row) * W + std::size_t(region.x);
            const std::size_t to = std::size_t(region.y - pv.y + row) * std::size_t(pv.w) +
                                   std::size_t(region.x - pv.x);
            if (image.has_color()) {
                composite::convert_pixels(&assembled.color[from * held], assembled.color_format,
                                          &image.color[to * bpp], image.color_format, w);
            }
            if (image.has_depth() && r.depth) {
                std::memcpy(&image.depth[to], &assembled.depth[from], w * 4);
            }
        }
    }
}

void VtkWindow::readback(const PlanTask& task, TaskStatistics& stats, composite::Image& into) {
    stats.color = into.has_color();
    stats.alpha = into.has_color() && !opaque;
    stats.depth = into.has_depth();
    read(task.pixel_viewport, into, &stats);
}

void VtkWindow::capture(PixelViewport pixel_viewport, composite::Image& into) {
    read(pixel_viewport, into);
}

void VtkWindow::replace(PixelViewport pixel_viewport, const composite::Image& image) {
    const std::size_t pixels = std::size_t(size.area());
    const std::size_t held = composite::bytes_per_pixel(held_format());
    if (!assembled.has_color()) {
        assembled.viewport = size;
        assembled.color_format = held_format();
        assembled.color.resize(pixels * held);
    }
    if (image.has_depth() && !assembled.has_depth()) assembled.depth.resize(pixels);
    // A clear still to do goes first: done at a later read, it would take
    // these pixels out of the touched region.
    bind();
    flush_clear();
    touched = composite::unite(touched, pixel_viewport);
    const std::size_t W = std::size_t(size.w);
    for (int row = 0; row < pixel_viewport.h; ++row) {
        const std::size_t to =
            std::size_t(pixel_viewport.y + row) * W + std::size_t(pixel_viewport.x);
        const std::size_t from = std::size_t(row) * std::size_t(pixel_viewport.w);
        composite::convert_pixels(
            &image.color[from * composite::bytes_per_pixel(image.color_format)], image.color_format,
            &assembled.color[to * held], assembled.color_format, std::size_t(pixel_viewport.w));
        if (image.has_depth()) {
            std::memcpy(&assembled.depth[to], &image.depth[from],
                        std::size_t(pixel_viewport.w) * 4);
        }
    }
    replaced.push_back({pixel_viewport, image.has_depth()});
}

void VtkWindow::show(const composite::Image& image) {
    bind();
    std::vector<unsigned char> pixels(image.color.begin(), image.color.end());
    vtkOpenGLRenderWindow* gl = window;
    gl->SetRGBACharPixelData(0, 0, image.viewport.w - 1, image.viewport.h - 1, pixels.data(), 0, 0,
                             0);
    touched = size;
    gl->Frame();
    last_draw.reset();
}

bool VtkWindow::finish(composite::Image& frame) {
    if (!fxaa || (quality && !quality->effects)) return false;
    bind();
    fxaa->apply(frame);
    return true;
}

VtkWindow::VtkWindow(std::unique_ptr<Context> gl, core::PixelViewport window_size,
                     std::shared_ptr<const SceneData> data, const std::string& name,
                     core::ColorFormat color_planes)
    : Impl({0, 0, window_size.w, window_size.h}, scene_clear_value(data->scene()), color_planes),
      context(std::move(gl)),
      scene(std::move(data)),
      volumes(scene),
      touched(size) {
    setup(name);
}

VtkWindow::~VtkWindow() {
    // VTK frees its GL objects on Finalize; the context must be current.
    context->make_current();
    renderer->RemoveAllViewProps();
    pieces.clear();
    volumes.clear();
    if (fxaa) fxaa->release();
    window->Finalize();
    context->release();
}

}  // namespace

std::unique_ptr<Window::Impl> make_vtk_window(Backend backend, core::PixelViewport size,
                                              std::shared_ptr<const SceneData> scene,
                                              const std::string& name, core::ColorFormat planes) {
    // VTK's timer log is one process-wide table that renders append to
    // without a lock, and the first entry allocates it: pipes rendering on
    // their own threads at once crashed in vtkTimerLog::MarkEventInternal.
    // Nothing here reads the log.
    static std::once_flag timer_log_off;
    std::call_once(timer_log_off, [] { vtkTimerLog::LoggingOff(); });
    auto context = create_context(backend, size.w, size.h, name);
    return std::make_unique<VtkWindow>(std::move(context), size, std::move(scene), name, planes);
}

}  // namespace tessera::render
