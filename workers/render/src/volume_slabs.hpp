// A VTK window's volume props: one per volume of the scene for the
// window's life, so that the voxels go to the GL once and a draw of another
// range moves the cropping planes only. Used on the window's thread alone,
// with its context current.
#pragma once

#include <vtkSmartPointer.h>
#include <vtkVolume.h>

#include <cstddef>
#include <map>
#include <memory>

#include "tessera/core/config.hpp"
#include "tessera/render/scene_data.hpp"

namespace tessera::render {

class VolumeSlabs {
public:
    explicit VolumeSlabs(std::shared_ptr<const SceneData> data);

    // Volume `volume` cropped to the slab of `range`, sampled
    // `sample_distance_scale` times its scene's sample distance apart.
    vtkVolume* slab(std::size_t volume, core::Range range, double sample_distance_scale);
    // Lets the props go; the context they were drawn in must be current.
    void clear();

private:
    vtkVolume* prop(std::size_t volume);

    std::shared_ptr<const SceneData> scene;
    std::map<std::size_t, vtkSmartPointer<vtkVolume>> volumes;
    // Per volume, its sample distance at full quality.
    std::map<std::size_t, float> sample_distances;
};

}  // namespace tessera::render
