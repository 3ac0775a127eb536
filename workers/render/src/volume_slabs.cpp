// A VTK window's volume props, one per volume of the scene, each drawn as
// the slab of a data range.
#include "volume_slabs.hpp"

#include <vtkColorTransferFunction.h>
#include <vtkDataArray.h>
#include <vtkGPUVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkVolumeProperty.h>

#include <algorithm>

#include "scene_data_impl.hpp"

namespace tessera::render {
namespace {

// An image of `shared`'s structure whose scalars are an array object of
// its own over `shared`'s voxels, which are not copied. VTK arrays are not
// safe to read from two threads: the GPU mapper asks the array for its
// finite range on every upload (vtkVolumeTexture::LoadVolume), which
// writes a cache inside the array, and windows on other pipes upload the
// same volume at the same time. Through one shared array, slabs now and
// then drew with a range another pipe was halfway through writing
// (PipelineTest.VolumeSlabsAlphaCompositedEqualOneWindowWithinALevel: up
// to 220 levels off, in about one run of three).
vtkSmartPointer<vtkImageData> voxels_of_own(vtkImageData* shared) {
    vtkDataArray* voxels = shared->GetPointData()->GetScalars();
    auto view = vtk::TakeSmartPointer(voxels->NewInstance());
    view->SetNumberOfComponents(voxels->GetNumberOfComponents());
    view->SetName(voxels->GetName());
    // Saved: the view never frees the scene's memory, which outlives the
    // window (the window holds the scene).
    view->SetVoidArray(voxels->GetVoidPointer(0), voxels->GetNumberOfValues(), 1);
    auto image = vtkSmartPointer<vtkImageData>::New();
    image->CopyStructure(shared);
    image->GetPointData()->SetScalars(view);
    return image;
}

}  // namespace

VolumeSlabs::VolumeSlabs(std::shared_ptr<const SceneData> data) : scene(std::move(data)) {}

// The range is a slab along z of the volume's extent, the order the
// planner sorts slabs in. Every slab is the whole volume cropped: rays
// enter at the volume's bounds whatever the range, so each slab samples the
// whole view's lattice along each ray, takes exactly the samples between
// its planes, and interpolates with the same neighbours at its faces. A
// copy of the slab's voxels instead started each slab's rays at its own
// faces: 0.54 % of the head's pixels off by up to 25 levels against one
// window, in bands along the seams.
vtkVolume* VolumeSlabs::slab(std::size_t volume, core::Range range, double sample_distance_scale) {
    vtkVolume* prop = this->prop(volume);
    auto* mapper = static_cast<vtkGPUVolumeRayCastMapper*>(prop->GetMapper());
    double bounds[6];
    mapper->GetInput()->GetBounds(bounds);
    const double z0 = bounds[4] + range.start * (bounds[5] - bounds[4]);
    const double z1 = bounds[4] + range.end * (bounds[5] - bounds[4]);
    mapper->SetCroppingRegionPlanes(bounds[0], bounds[1], bounds[2], bounds[3], z0, z1);
    mapper->SetSampleDistance(float(sample_distances.at(volume) * sample_distance_scale));
    return prop;
}

// One prop per volume for the window's life: the voxels go to the GL once,
// and a draw of another range moves the cropping planes only.
vtkVolume* VolumeSlabs::prop(std::size_t volume) {
    if (auto it = volumes.find(volume); it != volumes.end()) return it->second;
    const LoadedVolume& v = scene->impl().volumes[volume];
    const vtkSmartPointer<vtkImageData> image = voxels_of_own(v.image);
    double spacing[3];
    image->GetSpacing(spacing);

    const Volume& d = *v.description;
    vtkNew<vtkGPUVolumeRayCastMapper> mapper;
    mapper->SetInputData(image);
    mapper->SetAutoAdjustSampleDistances(0);
    const double voxel = std::min({spacing[0], spacing[1], spacing[2]});
    sample_distances[volume] = float(d.sample_distance * voxel);
    mapper->SetSampleDistance(sample_distances[volume]);
    mapper->SetCropping(1);
    mapper->SetCroppingRegionFlagsToSubVolume();

    vtkNew<vtkColorTransferFunction> color;
    for (const auto& p : d.transfer_function.color) color->AddRGBPoint(p[0], p[1], p[2], p[3]);
    vtkNew<vtkPiecewiseFunction> opacity;
    for (const auto& p : d.transfer_function.opacity) opacity->AddPoint(p[0], p[1]);
    vtkNew<vtkVolumeProperty> property;
    property->SetColor(color);
    property->SetScalarOpacity(opacity);
    property->SetScalarOpacityUnitDistance(voxel);
    if (d.labels) {
        property->SetInterpolationTypeToNearest();
    } else {
        property->SetInterpolationTypeToLinear();
    }
    property->SetShade(scene->scene().effects.has(Effect::volume_shading));

    auto prop = vtkSmartPointer<vtkVolume>::New();
    prop->SetMapper(mapper);
    prop->SetProperty(property);
    volumes.emplace(volume, prop);
    return prop;
}

void VolumeSlabs::clear() {
    volumes.clear();
    sample_distances.clear();
}

}  // namespace tessera::render
