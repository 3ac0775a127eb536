// A scene loaded for rendering: meshes read, fitted into the normalized cube
// [-0.5, 0.5]^3 and partitioned once for data ranges (mesh_partition.hpp);
// volumes read and fitted the same way. Loaded once per process on one
// thread, then shared read-only by every pipe's windows. With a level of
// detail below 1, each mesh comes a second time with about that fraction
// of its triangles, for the frames drawn while the camera moves.
#pragma once

#include <cstddef>
#include <memory>

#include "tessera/render/scene.hpp"

namespace tessera::render {

class SceneData {
public:
    // Reads every file the scene names; throws SceneError naming the file
    // and what is wrong with it, std::invalid_argument unless 0 < lod <= 1.
    explicit SceneData(Scene scene, double lod = 1);
    ~SceneData();
    SceneData(const SceneData&) = delete;
    SceneData& operator=(const SceneData&) = delete;

    const Scene& scene() const;
    std::size_t triangles() const;  // all meshes together
    // All meshes together at the level of detail asked for.
    std::size_t coarse_triangles() const;
    std::size_t voxels() const;     // all volumes together

    struct Impl;  // the VTK objects; see src/scene_data_impl.hpp
    const Impl& impl() const { return *impl_; }

private:
    std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::render
