// The VTK side of SceneData, for vtk_window.cpp.
#pragma once

#include <vtkImageData.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <array>
#include <vector>

#include "tessera/render/scene_data.hpp"

namespace tessera::render {

struct LoadedMesh {
    const Mesh* description = nullptr;
    // Normalized points with normals; triangles in Morton order as one
    // connectivity list, three point ids per triangle.
    vtkSmartPointer<vtkPolyData> points;
    std::vector<vtkIdType> triangles;
    std::size_t chunk = 1;  // triangles per culling piece
};

struct LoadedVolume {
    const Volume* description = nullptr;
    vtkSmartPointer<vtkImageData> image;  // origin and spacing normalized
    std::array<double, 2> scalar_range{0, 1};
};

struct SceneData::Impl {
    Scene scene;
    std::vector<LoadedMesh> meshes;
    // The meshes at the level of detail asked for, mesh by mesh; none when
    // full detail was asked for.
    std::vector<LoadedMesh> coarse;
    std::vector<LoadedVolume> volumes;
};

}  // namespace tessera::render
