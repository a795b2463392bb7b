// Where `sbvh render` looks from: --camera, the scene's entry in scenes/manifest.json
// (--manifest), or the renderer's automatic framing of the scene's bounds.
#pragma once

#include "render/camera.h"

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

}  // namespace app
