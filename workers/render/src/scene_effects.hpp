// A scene file's `effects`: each entry's name and parameters, and what the
// effects need of the rest of the scene. For scene.cpp only.
#pragma once

#include "scene_fields.hpp"

namespace tessera::render::scene_json {

// One entry of `effects` at `path`, added to `scene`.
void parse_effect(const json& v, const std::string& path, const std::string& file, Scene& scene);

// What the effects a parsed scene lists need of the rest of it; `root` is
// the scene's JSON and `f` its fields.
void check_effects(const Scene& scene, const Fields& f, const json& root);

}  // namespace tessera::render::scene_json
