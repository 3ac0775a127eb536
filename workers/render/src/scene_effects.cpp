#include "scene_effects.hpp"

#include <algorithm>
#include <optional>
#include <stdexcept>

namespace tessera::render {
namespace scene_json {
namespace {

// The one table of effects and their names in scene files.
constexpr std::pair<std::string_view, Effect> effect_names[] = {
    {"lighting", Effect::lighting},
    {"transparency", Effect::transparency},
    {"volume_shading", Effect::volume_shading},
    {"anti_aliasing", Effect::anti_aliasing},
    {"shadows", Effect::shadows},
    {"ambient_occlusion", Effect::ambient_occlusion},
    {"fxaa", Effect::fxaa},
};

std::string effect_list() {
    std::string names;
    for (const auto& [name, effect] : effect_names) {
        names += ' ';
        names += name;
    }
    return names;
}

// The parameters an entry of `effects` sets for its effect; `f` is the
// entry's object, or none for a plain name.
void parse_effect_parameters(Effect effect, Fields* f, EffectParameters& p) {
    if (!f) return;
    switch (effect) {
        case Effect::lighting:
        case Effect::volume_shading:
            break;
        case Effect::anti_aliasing: {
            auto& a = p.anti_aliasing;
            a.samples = f->integer("samples", a.samples, 2, 8);
            if (a.samples != 2 && a.samples != 4 && a.samples != 8) {
                f->fail(f->field("samples"), "expected 2, 4 or 8", a.samples);
            }
            break;
        }
        case Effect::transparency: {
            auto& t = p.transparency;
            t.peels = f->integer("peels", t.peels, 1, 64);
            t.occlusion_ratio = f->number("occlusion_ratio", t.occlusion_ratio, 0, 0.5);
            break;
        }
        case Effect::shadows:
            p.shadows.map_size = f->integer("map_size", p.shadows.map_size, 64, 8192);
            break;
        case Effect::ambient_occlusion: {
            auto& a = p.ambient_occlusion;
            a.radius = f->number("radius", a.radius, 1e-4, 1);
            a.kernel_size = f->integer("kernel_size", a.kernel_size, 1, 1000);
            a.bias = f->number("bias", a.bias, 0, 0.5);
            a.blur = f->boolean("blur", a.blur);
            break;
        }
        case Effect::fxaa: {
            auto& x = p.fxaa;
            x.relative_contrast_threshold =
                f->number("relative_contrast_threshold", x.relative_contrast_threshold, 0, 1);
            x.hard_contrast_threshold =
                f->number("hard_contrast_threshold", x.hard_contrast_threshold, 0, 1);
            x.subpixel_blend_limit =
                f->number("subpixel_blend_limit", x.subpixel_blend_limit, 0, 1);
            x.subpixel_contrast_threshold =
                f->number("subpixel_contrast_threshold", x.subpixel_contrast_threshold, 0, 1);
            x.endpoint_search_iterations =
                f->integer("endpoint_search_iterations", x.endpoint_search_iterations, 0, 64);
            break;
        }
    }
}

}  // namespace

// One entry of `effects`: a name, or an object with a "name" and the
// effect's parameters.
void parse_effect(const json& v, const std::string& path, const std::string& file, Scene& scene) {
    std::optional<Fields> object;
    const json* name = &v;
    if (v.is_object()) {
        object.emplace(v, path, file);
        name = object->find("name");
        if (!name) object->fail(object->field("name"), "expected the effect's name", v);
    } else if (!v.is_string()) {
        fail_in(file, path, "expected an effect's name or an object with its \"name\"", v);
    }
    const std::string where = object ? object->field("name") : path;
    Effect effect{};
    bool known = false;
    for (const auto& [n, e] : effect_names) {
        if (name->is_string() && name->get<std::string>() == n) {
            effect = e;
            known = true;
        }
    }
    if (!known) fail_in(file, where, "expected one of" + effect_list(), *name);
    if (scene.effects.has(effect)) fail_in(file, where, "expected each effect once", *name);
    scene.effects = scene.effects | effect;
    parse_effect_parameters(effect, object ? &*object : nullptr, scene.effect);
    if (object) object->finish();
}

// What the effects a scene lists need of the rest of it.
void check_effects(const Scene& scene, const Fields& f, const json& root) {
    if (scene.effects.has(Effect::ambient_occlusion) && !scene.opaque()) {
        f.fail("effects",
               std::string("expected an opaque scene for \"ambient_occlusion\": it darkens "
                           "surfaces by the depth of opaque ones near them, and this scene has ") +
                   (scene.volumes.empty() ? "translucent meshes" : "volumes"),
               root["effects"]);
    }
    if (!scene.effects.has(Effect::shadows)) return;
    const json& effects = root["effects"];
    if (!scene.effects.has(Effect::lighting)) {
        f.fail("effects",
               "expected \"lighting\" with \"shadows\": shadows are where a light "
               "does not reach, and an unlit scene has no light",
               effects);
    }
    if (std::none_of(scene.lights.begin(), scene.lights.end(),
                     [](const Light& l) { return l.kind == Light::Kind::scene; })) {
        f.fail("lights",
               "expected a light of kind \"scene\" for \"shadows\": a headlight casts every "
               "shadow straight behind what it lights, out of view",
               root.contains("lights") ? root["lights"] : json::array());
    }
    if (!scene.opaque()) {
        f.fail("effects",
               std::string("expected an opaque scene for \"shadows\": shadow maps are drawn for "
                           "opaque meshes, and this scene has ") +
                   (scene.volumes.empty() ? "translucent meshes" : "volumes"),
               effects);
    }
}

}  // namespace scene_json

std::string_view effect_name(Effect effect) {
    for (const auto& [name, e] : scene_json::effect_names) {
        if (e == effect) return name;
    }
    throw std::invalid_argument("effect " + std::to_string(int(effect)) + " has no name");
}

}  // namespace tessera::render
