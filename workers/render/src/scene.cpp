#include "tessera/render/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "scene_effects.hpp"
#include "scene_fields.hpp"
#include "tessera/core/json_limits.hpp"

namespace tessera::render {
namespace {

using namespace scene_json;
namespace fs = std::filesystem;

// What one scene may ask of every render client of its session: each bound
// lies far beyond the data sets Tessera ships (the 871k-triangle dragon, a
// 256^3 CT head) and far below what would exhaust a node's memory.
constexpr long long max_mesh_triangles = 50'000'000;  // about 2 GiB of vertices and normals
constexpr std::uint64_t max_volume_voxels = std::uint64_t{1} << 28;  // 645^3; 1 GiB as float32
constexpr std::size_t max_scene_items = 256;  // meshes, volumes, lights, cameras, effects
constexpr std::size_t max_transfer_function_points = 4096;
// A file a scene names is read whole: beyond this it is refused unread.
constexpr std::uintmax_t max_data_file_bytes = std::uintmax_t{2} << 30;

std::string fmt_voxels(const std::array<double, 3>& d) {
    std::ostringstream out;
    out << "[" << d[0] << ", " << d[1] << ", " << d[2] << "]";
    return out.str();
}

Light parse_light(const json& v, const std::string& path, const std::string& file) {
    Fields f(v, path, file);
    Light light;
    light.kind = f.choice<Light::Kind>(
        "kind", Light::Kind::headlight,
        {{"headlight", Light::Kind::headlight}, {"scene", Light::Kind::scene}});
    light.position = f.vec3("position", light.position);
    light.color = f.numbers<3>("color", light.color, 0, 1);
    light.intensity = f.number("intensity", light.intensity, 0, 100);
    f.finish();
    return light;
}

CameraPreset parse_camera(const json& v, const std::string& path, const std::string& file) {
    Fields f(v, path, file);
    CameraPreset preset;
    preset.name = f.string("name", "");
    if (preset.name.empty()) f.fail(f.field("name"), "expected a non-empty name", v);
    preset.camera.position = f.vec3("position", {0, 0, 2.2});
    preset.camera.focal_point = f.vec3("focal_point", {0, 0, 0});
    preset.camera.view_up = f.vec3("view_up", {0, 1, 0});
    f.finish();
    return preset;
}

Mesh parse_mesh(const json& v, const std::string& path, const std::string& file,
                const std::filesystem::path& directory) {
    Fields f(v, path, file);
    Mesh mesh;
    const std::string name = f.string("file", "");
    if (!name.empty())
        mesh.file = resolve_data_file(name, directory, file + ": " + f.field("file"));
    mesh.shape = f.choice<Mesh::Shape>(
        "shape", mesh.shape, {{"sphere", Mesh::Shape::sphere}, {"wave", Mesh::Shape::wave}});
    mesh.triangles = f.positive_integer("triangles", mesh.triangles);
    if (mesh.triangles > max_mesh_triangles) {
        f.fail(f.field("triangles"), "expected at most " + std::to_string(max_mesh_triangles),
               mesh.triangles);
    }
    mesh.color = f.numbers<3>("color", mesh.color, 0, 1);
    mesh.opacity = f.number("opacity", mesh.opacity, 0, 1);
    f.finish();
    return mesh;
}

TransferFunction parse_transfer_function(const json& v, const std::string& path,
                                         const std::string& file) {
    Fields f(v, path, file);
    TransferFunction tf;
    if (const json* color = f.array("color", max_transfer_function_points)) {
        for (std::size_t i = 0; i < color->size(); ++i) {
            tf.color.push_back(f.numbers<4>((*color)[i], item(f.field("color"), i), -1e300, 1e300));
        }
    }
    if (const json* opacity = f.array("opacity", max_transfer_function_points)) {
        for (std::size_t i = 0; i < opacity->size(); ++i) {
            tf.opacity.push_back(
                f.numbers<2>((*opacity)[i], item(f.field("opacity"), i), -1e300, 1e300));
        }
    }
    if (tf.color.empty()) f.fail(f.field("color"), "expected at least one [value r g b]", v);
    if (tf.opacity.empty()) f.fail(f.field("opacity"), "expected at least one [value alpha]", v);
    f.finish();
    return tf;
}

// A volume's voxels bound the memory every render client of its session
// spends on it, on the CPU and again as a 3D texture.
void check_voxels(Fields& f, std::string_view key, const std::array<double, 3>& d) {
    const double voxels = d[0] * d[1] * d[2];
    if (voxels > double(max_volume_voxels)) {
        f.fail_with(f.field(key),
                    "expected at most " + std::to_string(max_volume_voxels) + " voxels",
                    fmt_voxels(d));
    }
}

RawHeader parse_raw(const json& v, const std::string& path, const std::string& file) {
    Fields f(v, path, file);
    RawHeader raw;
    const json* dims = f.find("dimensions");
    if (!dims) f.fail(f.field("dimensions"), "expected the voxel counts [x y z]", v);
    auto d = f.numbers<3>(*dims, f.field("dimensions"), 1, 1 << 16);
    raw.dimensions = {int(d[0]), int(d[1]), int(d[2])};
    check_voxels(f, "dimensions", d);
    raw.spacing = f.numbers<3>("spacing", raw.spacing, 1e-9, 1e9);
    raw.type = f.choice<RawHeader::Type>("type", raw.type,
                                         {{"uint8", RawHeader::Type::uint8},
                                          {"uint16", RawHeader::Type::uint16},
                                          {"float32", RawHeader::Type::float32}});
    raw.little_endian = f.choice<bool>("endian", true, {{"little", true}, {"big", false}});
    f.finish();
    return raw;
}

Volume parse_volume(const json& v, const std::string& path, const std::string& file,
                    const std::filesystem::path& directory) {
    Fields f(v, path, file);
    Volume volume;
    const std::string name = f.string("file", "");
    if (!name.empty())
        volume.file = resolve_data_file(name, directory, file + ": " + f.field("file"));
    if (const json* raw = f.find("raw")) volume.raw = parse_raw(*raw, f.field("raw"), file);
    if (volume.raw && volume.file.empty()) {
        f.fail(f.field("raw"), "expected a \"file\" for the raw header to describe", v);
    }
    auto d = f.numbers<3>("dimensions", {64., 64., 64.}, 2, 4096);
    volume.dimensions = {int(d[0]), int(d[1]), int(d[2])};
    check_voxels(f, "dimensions", d);
    const json* tf = f.find("transfer_function");
    if (!tf) f.fail(f.field("transfer_function"), "expected a transfer function", v);
    volume.transfer_function = parse_transfer_function(*tf, f.field("transfer_function"), file);
    volume.sample_distance = f.number("sample_distance", volume.sample_distance, 0.05, 64);
    volume.labels = f.boolean("labels", volume.labels);
    f.finish();
    return volume;
}

}  // namespace

const core::Camera& Scene::camera(std::string_view preset) const {
    std::string names;
    for (const auto& c : cameras) {
        if (c.name == preset) return c.camera;
        names += (names.empty() ? "" : ", ") + c.name;
    }
    throw std::invalid_argument("camera: no preset \"" + std::string(preset) + "\" in scene \"" +
                                name + "\"; it has " + names);
}

Scene parse_scene(std::string_view text, std::string_view file_name,
                  const std::filesystem::path& directory) {
    const std::string file(file_name);
    json root;
    try {
        core::check_json_depth(text, core::max_json_depth, file);
    } catch (const std::invalid_argument& e) {
        throw SceneError(e.what());
    }
    try {
        root = json::parse(text);
    } catch (const json::parse_error& e) {
        throw SceneError(file + ": not JSON: " + e.what());
    }
    Fields f(root, "", file);
    Scene scene;
    scene.name = f.string("name", std::filesystem::path(file).stem().string());
    scene.background = f.numbers<3>("background", scene.background, 0, 1);
    if (const json* effects = f.array("effects", max_scene_items)) {
        for (std::size_t i = 0; i < effects->size(); ++i) {
            parse_effect((*effects)[i], item("effects", i), file, scene);
        }
    }
    scene.synthetic_coverage =
        f.choice<SyntheticCoverage>("synthetic_coverage", SyntheticCoverage::ranges,
                                    {{"ranges", SyntheticCoverage::ranges},
                                     {"dense", SyntheticCoverage::dense},
                                     {"sparse", SyntheticCoverage::sparse}});
    if (const json* lights = f.array("lights", max_scene_items)) {
        for (std::size_t i = 0; i < lights->size(); ++i) {
            scene.lights.push_back(parse_light((*lights)[i], item("lights", i), file));
        }
    }
    if (const json* cameras = f.array("cameras", max_scene_items)) {
        for (std::size_t i = 0; i < cameras->size(); ++i) {
            scene.cameras.push_back(parse_camera((*cameras)[i], item("cameras", i), file));
        }
    }
    if (scene.cameras.empty()) {
        // Far enough that the normalized cube's bounding sphere fits the
        // default wall frustum (half angle atan 0.5).
        scene.cameras = {{"front", {{0, 0, 2.2}, {0, 0, 0}, {0, 1, 0}}},
                         {"side", {{2.2, 0, 0}, {0, 0, 0}, {0, 1, 0}}},
                         {"top", {{0, 2.2, 0}, {0, 0, 0}, {0, 0, -1}}},
                         {"iso", {{1.27, 1.27, 1.27}, {0, 0, 0}, {0, 1, 0}}}};
    }
    if (const json* meshes = f.array("meshes", max_scene_items)) {
        for (std::size_t i = 0; i < meshes->size(); ++i) {
            scene.meshes.push_back(parse_mesh((*meshes)[i], item("meshes", i), file, directory));
            if (scene.meshes.back().opacity < 1 && !scene.effects.has(Effect::transparency)) {
                f.fail(item("meshes", i) + ".opacity",
                       "expected 1 unless \"effects\" lists \"transparency\"",
                       (*meshes)[i]["opacity"]);
            }
        }
    }
    if (const json* volumes = f.array("volumes", max_scene_items)) {
        for (std::size_t i = 0; i < volumes->size(); ++i) {
            scene.volumes.push_back(
                parse_volume((*volumes)[i], item("volumes", i), file, directory));
        }
    }
    if (scene.meshes.empty() && scene.volumes.empty()) {
        f.fail("meshes", "expected at least one mesh or volume", root);
    }
    check_effects(scene, f, root);
    f.finish();
    return scene;
}

Scene load_scene(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw SceneError(file.string() + ": cannot open the scene file");
    std::ostringstream text;
    text << in.rdbuf();
    return parse_scene(text.str(), file.string(), file.parent_path());
}

std::vector<std::filesystem::path> data_roots(const std::filesystem::path& directory) {
    std::vector<fs::path> roots{directory};
    if (const char* env = std::getenv("TESSERA_DATA_DIR"); env && *env) roots.emplace_back(env);
    roots.emplace_back(TESSERA_DATA_DIR);
    return roots;
}

namespace {

// Whether `path` (absolute and normal) lies in `root`, by whole components.
bool lies_in(const fs::path& path, const fs::path& root) {
    auto p = path.begin();
    for (auto r = root.begin(); r != root.end(); ++r, ++p) {
        if (r->empty()) continue;  // the trailing "" of "/a/b/"
        if (p == path.end() || *p != *r) return false;
    }
    return true;
}

}  // namespace

std::filesystem::path resolve_data_file(const std::filesystem::path& name,
                                        const std::filesystem::path& directory,
                                        std::string_view field) {
    const auto roots = data_roots(directory);
    std::string folders;
    for (const auto& root : roots) folders += " " + root.string();
    // Whether a name leads out of the data folders is decided from the
    // name and the folders alone (absolute paths, "..", taken lexically),
    // before the file system is asked anything: so that the answer for a
    // path outside is one answer whether or not it exists.
    std::vector<fs::path> candidates;
    for (const auto& root : roots) {
        std::error_code ec;
        const fs::path base = fs::absolute(root, ec).lexically_normal();
        if (ec) continue;
        const fs::path candidate = (name.is_absolute() ? name : base / name).lexically_normal();
        if (lies_in(candidate, base) &&
            std::find(candidates.begin(), candidates.end(), candidate) == candidates.end()) {
            candidates.push_back(candidate);
        }
    }
    if (candidates.empty()) {
        throw SceneError(std::string(field) + ": " + name.string() +
                         ": expected a file in the data folders (" + folders.substr(1) + ")");
    }
    // Inside by name, the file must be inside where it leads too, every
    // symlink followed; a link out counts as no file at all, as a link to
    // nothing does, so that what lies outside shows in no answer.
    std::vector<fs::path> real_roots;
    for (const auto& root : roots) {
        std::error_code ec;
        auto real = fs::canonical(root, ec);
        if (!ec) real_roots.push_back(std::move(real));
    }
    std::string searched;
    for (const auto& candidate : candidates) {
        searched += " " + candidate.string();
        std::error_code ec;
        const fs::path real = fs::canonical(candidate, ec);
        if (ec || !fs::is_regular_file(real, ec) ||
            std::none_of(real_roots.begin(), real_roots.end(),
                         [&](const fs::path& root) { return lies_in(real, root); })) {
            continue;
        }
        if (const auto bytes = fs::file_size(real, ec); !ec && bytes > max_data_file_bytes) {
            throw SceneError(std::string(field) + ": " + name.string() + " has " +
                             std::to_string(bytes) + " bytes, expected at most " +
                             std::to_string(max_data_file_bytes));
        }
        return real;
    }
    throw SceneError(std::string(field) + ": no file " + name.string() + "; searched" + searched +
                     " (run deploy/fetch-data.sh for the shipped data sets)");
}

}  // namespace tessera::render
