// The GLB writer: one indexed mesh, geometry only, which load_gltf reads back bit for bit.
#include "scene/scene.h"

#include "util/atomic_file.h"
#include "util/hash.h"

#include <tiny_gltf.h>

#include <glm/common.hpp>
#include <glm/vec3.hpp>

#include <cstring>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <unordered_map>

namespace scene {
namespace {
struct VertexKey {
    uint32_t bits[3];
    bool operator==(const VertexKey& o) const {
        return bits[0] == o.bits[0] && bits[1] == o.bits[1] && bits[2] == o.bits[2];
    }
};
struct VertexKeyHash {
    size_t operator()(const VertexKey& k) const {
        uint64_t h = 0;
        for (uint32_t b : k.bits) h = util::splitmix64_mix(h ^ b);
        return size_t(h);
    }
};

void append_bytes(std::vector<unsigned char>& out, const void* p, size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    out.insert(out.end(), c, c + n);
}
}  // namespace

void write_glb(const std::string& path, const sbvh::TriangleSoup& triangles) {
    if (triangles.empty()) throw std::invalid_argument("write_glb: " + path + ": no triangles to write");

    // Share bitwise-equal vertices (so -0 and +0 stay apart and the round trip is exact).
    std::unordered_map<VertexKey, uint32_t, VertexKeyHash> ids;
    ids.reserve(triangles.size() * 3 / 2);
    std::vector<sbvh::Vec3> vertices;
    std::vector<uint32_t> indices;
    indices.reserve(triangles.size() * 3);
    sbvh::Vec3 lo(std::numeric_limits<float>::infinity()), hi(-std::numeric_limits<float>::infinity());
    for (size_t t = 0; t < triangles.size(); ++t) {
        if (!triangles[t].is_finite())
            throw std::invalid_argument("write_glb: " + path + ": triangle " + std::to_string(t) + " is not finite");
        for (const sbvh::Vec3& p : triangles[t].v) {
            VertexKey key;
            std::memcpy(&key.bits[0], &p.x, 4);
            std::memcpy(&key.bits[1], &p.y, 4);
            std::memcpy(&key.bits[2], &p.z, 4);
            const auto [it, added] = ids.emplace(key, uint32_t(vertices.size()));
            if (added) {
                if (vertices.size() == UINT32_MAX) throw std::runtime_error("write_glb: " + path + ": too many vertices");
                vertices.push_back(p);
                lo = glm::min(lo, p);
                hi = glm::max(hi, p);
            }
            indices.push_back(it->second);
        }
    }

    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "sbvh generate";
    tinygltf::Buffer buffer;
    buffer.data.reserve(vertices.size() * 12 + indices.size() * 4);
    for (const sbvh::Vec3& v : vertices) {
        const float xyz[3] = {v.x, v.y, v.z};
        append_bytes(buffer.data, xyz, 12);
    }
    const size_t index_offset = buffer.data.size();
    append_bytes(buffer.data, indices.data(), indices.size() * 4);
    model.buffers.push_back(std::move(buffer));

    tinygltf::BufferView position_view;
    position_view.buffer = 0;
    position_view.byteOffset = 0;
    position_view.byteLength = index_offset;
    position_view.target = TINYGLTF_TARGET_ARRAY_BUFFER;
    tinygltf::BufferView index_view;
    index_view.buffer = 0;
    index_view.byteOffset = index_offset;
    index_view.byteLength = indices.size() * 4;
    index_view.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
    model.bufferViews = {position_view, index_view};

    tinygltf::Accessor positions;
    positions.bufferView = 0;
    positions.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    positions.type = TINYGLTF_TYPE_VEC3;
    positions.count = vertices.size();
    positions.minValues = {lo.x, lo.y, lo.z};
    positions.maxValues = {hi.x, hi.y, hi.z};
    tinygltf::Accessor index_accessor;
    index_accessor.bufferView = 1;
    index_accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    index_accessor.type = TINYGLTF_TYPE_SCALAR;
    index_accessor.count = indices.size();
    index_accessor.minValues = {0.0};
    index_accessor.maxValues = {double(vertices.size() - 1)};
    model.accessors = {positions, index_accessor};

    tinygltf::Primitive primitive;
    primitive.attributes["POSITION"] = 0;
    primitive.indices = 1;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    tinygltf::Mesh mesh;
    mesh.primitives.push_back(primitive);
    model.meshes.push_back(mesh);
    tinygltf::Node node;
    node.mesh = 0;
    model.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.nodes.push_back(0);
    model.scenes.push_back(scene);
    model.defaultScene = 0;

    try {
        util::write_file_atomically(path, [&](std::ostream& out) {
            tinygltf::TinyGLTF writer;
            if (!writer.WriteGltfSceneToStream(&model, out, false, true)) throw std::runtime_error("tinygltf failed");
        });
    } catch (const std::exception&) {
        throw std::runtime_error("write_glb: cannot write " + path);
    }
}

}  // namespace scene
