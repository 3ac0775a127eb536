// A scene file (configs/scenes/*.json): what the worker draws, as data.
// Parsing checks every field; loading the meshes and volumes it names is
// scene_data.hpp's job. All geometry is fitted into the planner's normalized
// model, the cube [-0.5, 0.5]^3, so cameras and data ranges mean the same
// for every data set.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::render {

using Color = std::array<double, 3>;

// What a scene asks the worker to enable; anything not asked for is off,
// and costs nothing: no pass, no buffer, no readback.
enum class Effect : std::uint8_t {
    lighting = 1,            // Phong shading of meshes; off: flat, unlit color
    transparency = 2,        // meshes with opacity < 1 and alpha in the frame
    volume_shading = 4,      // gradient shading of volumes
    anti_aliasing = 8,       // multisampling (MSAA)
    shadows = 16,            // shadow maps of the scene lights
    ambient_occlusion = 32,  // screen-space ambient occlusion (SSAO)
    fxaa = 64,               // fast approximate anti-aliasing, a screen-space filter
};
using EffectMask = core::Mask<Effect>;

// The effects' parameters, as a scene's `effects` entries set them: a plain
// name takes these defaults, an object ({"name": "shadows", "map_size":
// 2048}) sets some. Lengths are in the normalized model, the unit cube.
struct EffectParameters {
    struct AntiAliasing {
        int samples = 4;  // 2, 4 or 8
    } anti_aliasing;
    struct Transparency {
        int peels = 4;               // depth peeling's most layers
        double occlusion_ratio = 0;  // stop peeling when fewer pixels change; 0: exact
    } transparency;
    struct Shadows {
        int map_size = 1024;  // the shadow map's side in texels, per light
    } shadows;
    struct AmbientOcclusion {
        double radius = 0.05;  // the sampled hemisphere's radius
        int kernel_size = 32;  // samples per pixel
        double bias = 0.01;    // depth difference below which a sample does not occlude
        bool blur = false;     // a 3x3 blur of the occlusion before it is applied
    } ambient_occlusion;
    struct Fxaa {
        double relative_contrast_threshold = 1. / 8;
        double hard_contrast_threshold = 1. / 16;
        double subpixel_blend_limit = 3. / 4;
        double subpixel_contrast_threshold = 1. / 4;
        int endpoint_search_iterations = 12;
    } fxaa;
};

// The effect's name in scene files and messages.
std::string_view effect_name(Effect effect);

// What the synthetic backend draws, which no GL backend reads. `ranges`:
// a draw fills the cells whose data value lies in its range, so every pixel
// belongs to one range and DB splits composite into the single-channel
// image bit for bit. `dense`: every range fills every pixel, at depths that
// differ by range, as overlapping geometry does. `sparse`: as dense, inside
// a disk in the middle of the window that covers a quarter of it, as one
// object in the view does. The compositing bench draws dense and sparse
// images so.
enum class SyntheticCoverage : std::uint8_t { ranges, dense, sparse };

struct Light {
    enum class Kind : std::uint8_t { headlight, scene };
    Kind kind = Kind::headlight;
    core::Vec3 position{1, 1, 1};  // scene lights only, in model coordinates
    Color color{1, 1, 1};
    double intensity = 1;
};

struct CameraPreset {
    std::string name;
    core::Camera camera;
};

// A mesh from a file (PLY, gzipped PLY, OBJ, STL, VTP, OFF) or a procedural
// one with about `triangles` triangles.
struct Mesh {
    std::filesystem::path file;  // empty: procedural
    enum class Shape : std::uint8_t { sphere, wave } shape = Shape::sphere;
    long long triangles = 20000;
    Color color{.8, .8, .8};
    double opacity = 1;
};

struct TransferFunction {
    std::vector<std::array<double, 4>> color;    // value, r, g, b
    std::vector<std::array<double, 2>> opacity;  // value, alpha per voxel of depth
};

// Raw voxels: the header a .raw file has no room for.
struct RawHeader {
    std::array<int, 3> dimensions{0, 0, 0};
    std::array<double, 3> spacing{1, 1, 1};
    enum class Type : std::uint8_t { uint8, uint16, float32 } type = Type::uint8;
    bool little_endian = true;
};

// A volume from a file (VTI, MHA, NIfTI, raw) or a procedural scalar field.
struct Volume {
    std::filesystem::path file;  // empty: procedural
    std::optional<RawHeader> raw;
    std::array<int, 3> dimensions{64, 64, 64};  // procedural only
    TransferFunction transfer_function;
    // Ray step in voxels: the accuracy/time knob (1 = one sample per voxel).
    double sample_distance = 1;
    bool labels = false;  // label data: nearest interpolation, no blending of classes
};

struct Scene {
    std::string name;
    Color background{0, 0, 0};
    EffectMask effects;
    EffectParameters effect;  // read for the effects in `effects` only
    std::vector<Light> lights;
    std::vector<CameraPreset> cameras;  // the first is the default
    std::vector<Mesh> meshes;
    std::vector<Volume> volumes;
    SyntheticCoverage synthetic_coverage = SyntheticCoverage::ranges;

    bool opaque() const { return volumes.empty() && !effects.has(Effect::transparency); }
    // The named preset; throws std::invalid_argument listing the names.
    const core::Camera& camera(std::string_view preset) const;
};

// A fault in a scene file: the file, the JSON field path and what was
// expected, e.g. `dragon.json: meshes[0].triangles: expected a positive
// integer, got -3`.
class SceneError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Parses scene JSON, at most core::max_json_depth levels deep. Relative
// file names resolve against `directory`, then against the data folders
// (see resolve_data_file). A scene asks for bounded work: at most 256
// meshes, volumes, lights or cameras, 50 million triangles per mesh, 2^28
// voxels per volume, 4096 transfer function points, files of 2 GiB.
Scene parse_scene(std::string_view json, std::string_view file_name,
                  const std::filesystem::path& directory);
// Reads and parses a scene file; throws SceneError (unreadable file too).
Scene load_scene(const std::filesystem::path& file);

// The folders a scene's files may lie in: `directory` (where the scene
// came from), $TESSERA_DATA_DIR when set, and the build's data folder.
std::vector<std::filesystem::path> data_roots(const std::filesystem::path& directory);

// The file `name` names (absolute, or relative to each data root in turn),
// with every symlink followed, when it lies inside one of data_roots() both
// by name and where its links lead. A name that leads out of them (an
// absolute path elsewhere, "..") is refused by the name alone, with one
// message whether or not its target exists; a name inside that leads to no
// regular file inside (missing, or a symlink out) is refused listing the
// places searched, alike whatever lies outside. Throws SceneError starting
// with `field`.
std::filesystem::path resolve_data_file(const std::filesystem::path& name,
                                        const std::filesystem::path& directory,
                                        std::string_view field);

}  // namespace tessera::render
