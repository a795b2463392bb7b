// Scenes: a triangle soup in world space plus what the loader saw on the way.
#pragma once

#include "core/triangle.h"

#include <cstdint>
#include <stdexcept>
#include <string>

namespace scene {

// Thrown for any input the loader rejects. what() names the file and the offending element
// (mesh, primitive, accessor, index) so that the user can find it.
struct SceneError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct LoadStats {
    uint64_t meshes = 0;              // distinct meshes in the file
    uint64_t mesh_instances = 0;      // (node, mesh) pairs drawn
    uint64_t primitives = 0;          // triangle primitives drawn (counting instancing)
    uint64_t skipped_primitives = 0;  // points / lines primitives skipped
};

struct Scene {
    std::string name;  // file stem
    sbvh::TriangleSoup triangles;
    LoadStats stats;
};

struct LoadOptions {
    // Read buffers given by a URI relative to the file. Off, only embedded ones (a data: URI,
    // a GLB's BIN chunk) load and any other is an error, so that what a fuzzer writes cannot
    // reach the file system.
    bool external_files = true;
    // Refuse a scene that draws more triangles than this, before its soup grows past it (a
    // small file can draw a large mesh from many nodes); max_triangles_why says why in the
    // message.
    uint64_t max_triangles = UINT64_MAX;
    std::string max_triangles_why = "the limit";
};

// Loads a .gltf (+ .bin) or .glb file: positions and indices only, node transforms applied,
// each mesh drawn once per node that references it. Throws SceneError on bad input.
Scene load_gltf(const std::string& path, const LoadOptions& options = {});

// The same from bytes in memory: `name` stands for the file in every message and names the
// scene. Buffers given by a URI are read relative to `base_dir`.
Scene load_gltf_from_memory(const unsigned char* bytes, size_t size, const std::string& name,
                            const std::string& base_dir, const LoadOptions& options = {});

// Writes one indexed mesh (bitwise-equal vertices shared) as a GLB, atomically
// (util::write_file_atomically). Throws std::runtime_error (temp removed) on failure,
// std::invalid_argument for an empty or non-finite soup.
void write_glb(const std::string& path, const sbvh::TriangleSoup& triangles);

}  // namespace scene
