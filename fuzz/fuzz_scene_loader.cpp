// Fuzz target: the glTF / GLB loader (tinygltf and scene/gltf_loader.cpp) on any bytes,
// embedded buffers only. Bad input must end in scene::SceneError whose message names the
// input; a scene that loads has only finite triangles. Any other exception, a crash or a
// sanitizer report is a finding.
#include "scene/scene.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const std::string name = "fuzz-input.glb";
    // No external files; and at most 4M triangles (144 MB of soup), so that a file that draws
    // a mesh from many nodes is refused, as the app refuses one past its memory limit, well
    // within libFuzzer's 2 GB.
    static const scene::LoadOptions no_files = [] {
        scene::LoadOptions o;
        o.external_files = false;
        o.max_triangles = uint64_t(1) << 22;
        o.max_triangles_why = "the fuzz target's limit";
        return o;
    }();
    try {
        const scene::Scene s = scene::load_gltf_from_memory(data, size, name, "", no_files);
        for (size_t i = 0; i < s.triangles.size(); ++i)
            for (const sbvh::Vec3& v : s.triangles[i].v)
                if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
                    std::fprintf(stderr, "fuzz_scene_loader: triangle %zu of a loaded scene is not finite\n", i);
                    std::abort();
                }
        if (s.triangles.empty()) {
            std::fprintf(stderr, "fuzz_scene_loader: a scene without triangles loaded\n");
            std::abort();
        }
    } catch (const scene::SceneError& e) {
        if (std::string(e.what()).rfind(name + ": ", 0) != 0) {
            std::fprintf(stderr, "fuzz_scene_loader: an error that does not name the file: %s\n", e.what());
            std::abort();
        }
    }
    return 0;
}
