// Where `sbvh render` looks from: --camera, the scene's entry in scenes/manifest.json
// (--manifest), or the renderer's automatic framing of the scene's bounds; and its --size.
// No builder in here: tools/embree reads the same options with these.
#pragma once

#include "render/camera.h"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace app {

// The camera of `scene_path`'s entry in the project's scene manifest (scenes/manifest.json:
// {"scenes": [{"name", "path", "camera": {"eye", "target", "up"?, "fov_deg"?}}, ...]}).
// An entry matches when its "path" has the scene's file name or its "name" is the scene's
// file stem. Returns nullopt when no entry matches or the matching entry has no camera
// (null); throws std::runtime_error naming the manifest and the entry for anything
// malformed, including keys the format does not have.
std::optional<rt::Camera> manifest_camera(const std::string& manifest_path, const std::string& scene_path);

// The camera --camera (text) or --manifest (a path) ask for, --camera first; nullopt when
// neither is given (framed automatically). `source` becomes "option", "manifest" or stays as
// it is. Throws std::runtime_error when the manifest has no camera for the scene.
std::optional<rt::Camera> chosen_camera(const std::string& camera, const std::string& manifest,
                                        const std::string& scene_path, std::string& source);

// A render-unit point in scene units (render/framing.h), for the reports; double, since a
// framed scene may lie beyond float.
nlohmann::json scene_point_json(const glm::vec3& v, int scale_exp);

// "WxH" with both sides positive; throws std::runtime_error otherwise.
void parse_image_size(const std::string& text, int& width, int& height);

}  // namespace app
