// glTF 2.0 loader: tinygltf parses the file, this code checks every accessor it reads and
// flattens the node tree into a world-space triangle soup.
#include "scene/scene.h"

#include <tiny_gltf.h>

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

namespace scene {
namespace {

// GLB container constants (glTF 2.0 spec, "Binary glTF Layout").
constexpr uint32_t kGlbMagic = 0x46546C67;      // "glTF"
constexpr uint32_t kGlbChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kGlbChunkBin = 0x004E4942;   // "BIN\0"

// Textures are irrelevant to geometry: accept every image without decoding it, so that a
// scene whose image files are missing or undecodable still loads.
bool ignore_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                  const unsigned char*, int, void*) {
    return true;
}

std::string file_stem(const std::string& path) {
    const size_t slash = path.find_last_of("/\\");
    std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    const size_t dot = name.find_last_of('.');
    if (dot != std::string::npos && dot > 0) name.resize(dot);
    return name;
}

std::string parent_dir(const std::string& path) {
    const size_t slash = path.find_last_of("/\\");
    return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

uint32_t read_u32(const unsigned char* p) {
    // GLB is little-endian, like every host this project targets; memcpy avoids misaligned loads.
    uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
}

std::string component_type_name(int t) {
    switch (t) {
        case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE (5120)";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE (5121)";
        case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT (5122)";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT (5123)";
        case TINYGLTF_COMPONENT_TYPE_INT: return "INT (5124)";
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT (5125)";
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT (5126)";
        case TINYGLTF_COMPONENT_TYPE_DOUBLE: return "DOUBLE (5130)";
        default: return std::to_string(t);
    }
}

std::string type_name(int t) {
    switch (t) {
        case TINYGLTF_TYPE_SCALAR: return "SCALAR";
        case TINYGLTF_TYPE_VEC2: return "VEC2";
        case TINYGLTF_TYPE_VEC3: return "VEC3";
        case TINYGLTF_TYPE_VEC4: return "VEC4";
        case TINYGLTF_TYPE_MAT2: return "MAT2";
        case TINYGLTF_TYPE_MAT3: return "MAT3";
        case TINYGLTF_TYPE_MAT4: return "MAT4";
        default: return std::to_string(t);
    }
}

template <typename V>
std::string format_vec(const V& v) {
    std::ostringstream s;
    s.precision(9);
    s << "(" << v.x << ", " << v.y << ", " << v.z << ")";
    return s.str();
}

// Contiguous or strided elements of one accessor, already bounds-checked. base == nullptr
// means the accessor has no bufferView: every element is zero (glTF 2.0, 3.6.2.1).
struct AccessorView {
    const unsigned char* base = nullptr;
    size_t stride = 0;
    size_t count = 0;
};

class Loader {
public:
    Loader(const std::string& path, const tinygltf::Model& model, const LoadOptions& options)
        : path_(path), model_(model), options_(options) {}

    Scene run() {
        Scene scene;
        scene.name = file_stem(path_);
        check_extensions();

        std::vector<int> roots;
        const auto& scenes = model_.scenes;
        if (!scenes.empty()) {
            int s = model_.defaultScene;
            if (s < 0) s = 0;
            if (size_t(s) >= scenes.size())
                fail("default scene " + std::to_string(s) + " does not exist (" +
                     std::to_string(scenes.size()) + " scenes)");
            roots = scenes[size_t(s)].nodes;
        } else {
            // No scenes: draw every node that is nobody's child.
            std::vector<char> is_child(model_.nodes.size(), 0);
            for (const auto& n : model_.nodes)
                for (int c : n.children)
                    if (c >= 0 && size_t(c) < is_child.size()) is_child[size_t(c)] = 1;
            for (size_t i = 0; i < model_.nodes.size(); ++i)
                if (!is_child[i]) roots.push_back(int(i));
        }

        on_path_.assign(model_.nodes.size(), 0);
        for (int r : roots) visit(r, glm::dmat4(1.0));

        scene.stats = stats_;
        scene.stats.meshes = model_.meshes.size();
        if (soup_.empty()) {
            std::ostringstream s;
            s << "scene has no triangles to draw (" << model_.meshes.size() << " meshes, "
              << stats_.mesh_instances << " mesh instances, " << stats_.primitives
              << " triangle primitives, " << stats_.skipped_primitives
              << " points/lines primitives skipped)";
            fail(s.str());
        }
        scene.triangles = std::move(soup_);
        return scene;
    }

private:
    [[noreturn]] void fail(const std::string& what) const { throw SceneError(path_ + ": " + what); }

    void check_extensions() const {
        // These change where geometry lives; ignoring them would silently load garbage.
        static const char* const unsupported[] = {"KHR_draco_mesh_compression",
                                                  "EXT_meshopt_compression",
                                                  "EXT_mesh_gpu_instancing"};
        for (const std::string& e : model_.extensionsRequired)
            for (const char* u : unsupported)
                if (e == u) fail("requires extension " + e + ", which this loader does not support");
    }

    std::string node_label(int n) const {
        std::string s = "node " + std::to_string(n);
        if (!model_.nodes[size_t(n)].name.empty()) s += " \"" + model_.nodes[size_t(n)].name + "\"";
        return s;
    }

    std::string prim_label(int mesh, size_t prim) const {
        std::string s = "mesh " + std::to_string(mesh);
        if (!model_.meshes[size_t(mesh)].name.empty())
            s += " \"" + model_.meshes[size_t(mesh)].name + "\"";
        return s + " primitive " + std::to_string(prim);
    }

    glm::dmat4 local_transform(int n) const {
        const tinygltf::Node& node = model_.nodes[size_t(n)];
        auto check = [&](const std::vector<double>& v, size_t want, const char* what) {
            if (!v.empty() && v.size() != want)
                fail(node_label(n) + " has " + what + " with " + std::to_string(v.size()) +
                     " values, expected " + std::to_string(want));
            for (double x : v)
                if (!std::isfinite(x)) fail(node_label(n) + " has a non-finite " + what);
        };
        check(node.matrix, 16, "matrix");
        check(node.translation, 3, "translation");
        check(node.rotation, 4, "rotation");
        check(node.scale, 3, "scale");

        glm::dmat4 m(1.0);
        if (node.matrix.size() == 16) {
            // glTF stores matrices column-major, as glm does.
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[size_t(c * 4 + r)];
            return m;
        }
        // M = T * R * S. The quaternion (x, y, z, w) is used as stored, as viewers do.
        double sx = 1, sy = 1, sz = 1;
        if (node.scale.size() == 3) sx = node.scale[0], sy = node.scale[1], sz = node.scale[2];
        double qx = 0, qy = 0, qz = 0, qw = 1;
        if (node.rotation.size() == 4)
            qx = node.rotation[0], qy = node.rotation[1], qz = node.rotation[2], qw = node.rotation[3];
        const double r00 = 1 - 2 * (qy * qy + qz * qz), r01 = 2 * (qx * qy - qz * qw),
                     r02 = 2 * (qx * qz + qy * qw);
        const double r10 = 2 * (qx * qy + qz * qw), r11 = 1 - 2 * (qx * qx + qz * qz),
                     r12 = 2 * (qy * qz - qx * qw);
        const double r20 = 2 * (qx * qz - qy * qw), r21 = 2 * (qy * qz + qx * qw),
                     r22 = 1 - 2 * (qx * qx + qy * qy);
        // m[column][row]
        m[0][0] = r00 * sx, m[0][1] = r10 * sx, m[0][2] = r20 * sx;
        m[1][0] = r01 * sy, m[1][1] = r11 * sy, m[1][2] = r21 * sy;
        m[2][0] = r02 * sz, m[2][1] = r12 * sz, m[2][2] = r22 * sz;
        if (node.translation.size() == 3) {
            m[3][0] = node.translation[0];
            m[3][1] = node.translation[1];
            m[3][2] = node.translation[2];
        }
        return m;
    }

    // Depth-first over the node tree with an explicit stack: a long node chain in a
    // malformed file must not overflow the call stack.
    void visit(int root, const glm::dmat4& parent) {
        struct Frame {
            int node;
            glm::dmat4 world;
            size_t next_child;
        };
        std::vector<Frame> stack;
        auto enter = [&](int n, const glm::dmat4& up) {
            if (n < 0 || size_t(n) >= model_.nodes.size())
                fail("node " + std::to_string(n) + " does not exist (" + std::to_string(model_.nodes.size()) +
                     " nodes)");
            if (on_path_[size_t(n)]) fail(node_label(n) + " is its own ancestor (cycle in the node tree)");
            on_path_[size_t(n)] = 1;
            const glm::dmat4 world = up * local_transform(n);
            const int mesh = model_.nodes[size_t(n)].mesh;
            if (mesh >= 0) {
                if (size_t(mesh) >= model_.meshes.size())
                    fail(node_label(n) + " references mesh " + std::to_string(mesh) + " but there are " +
                         std::to_string(model_.meshes.size()) + " meshes");
                draw_mesh(n, mesh, world);
            }
            stack.push_back({n, world, 0});
        };
        enter(root, parent);
        while (!stack.empty()) {
            Frame& top = stack.back();
            const std::vector<int>& children = model_.nodes[size_t(top.node)].children;
            if (top.next_child < children.size()) {
                const int child = children[top.next_child++];
                const glm::dmat4 world = top.world;  // enter() may reallocate the stack
                enter(child, world);
            } else {
                on_path_[size_t(top.node)] = 0;
                stack.pop_back();
            }
        }
    }

    AccessorView view(int accessor, size_t element_size, const std::string& where) const {
        if (accessor < 0 || size_t(accessor) >= model_.accessors.size())
            fail(where + " uses accessor " + std::to_string(accessor) + " but there are " +
                 std::to_string(model_.accessors.size()) + " accessors");
        const tinygltf::Accessor& a = model_.accessors[size_t(accessor)];
        const std::string name = "accessor " + std::to_string(accessor);
        if (a.sparse.isSparse) fail(where + ": " + name + " is sparse; sparse accessors are not supported");

        AccessorView v;
        v.count = a.count;
        v.stride = element_size;
        if (a.bufferView < 0) return v;  // all zeros
        if (size_t(a.bufferView) >= model_.bufferViews.size())
            fail(where + ": " + name + " uses bufferView " + std::to_string(a.bufferView) +
                 " but there are " + std::to_string(model_.bufferViews.size()) + " bufferViews");
        const tinygltf::BufferView& bv = model_.bufferViews[size_t(a.bufferView)];
        const std::string bv_name = "bufferView " + std::to_string(a.bufferView);
        if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size())
            fail(where + ": " + bv_name + " uses buffer " + std::to_string(bv.buffer) + " but there are " +
                 std::to_string(model_.buffers.size()) + " buffers");
        const size_t buffer_size = model_.buffers[size_t(bv.buffer)].data.size();
        if (bv.byteOffset > buffer_size || bv.byteLength > buffer_size - bv.byteOffset)
            fail(where + ": " + bv_name + " (offset " + std::to_string(bv.byteOffset) + ", length " +
                 std::to_string(bv.byteLength) + ") runs past the end of buffer " +
                 std::to_string(bv.buffer) + " (" + std::to_string(buffer_size) + " bytes)");
        if (bv.byteStride != 0) {
            if (bv.byteStride < element_size)
                fail(where + ": " + bv_name + " has byteStride " + std::to_string(bv.byteStride) +
                     ", smaller than the " + std::to_string(element_size) + "-byte elements of " + name);
            v.stride = bv.byteStride;
        }
        if (a.count > 0) {
            // Last byte read: byteOffset + (count - 1) * stride + element_size, checked
            // without overflow.
            const size_t limit = bv.byteLength;
            const bool fits = a.byteOffset <= limit && element_size <= limit - a.byteOffset &&
                              (a.count - 1) <= (limit - a.byteOffset - element_size) / v.stride;
            if (!fits)
                fail(where + ": " + name + " (" + std::to_string(a.count) + " elements of " +
                     std::to_string(element_size) + " bytes, stride " + std::to_string(v.stride) +
                     ", offset " + std::to_string(a.byteOffset) + ") runs past the end of " + bv_name +
                     " (" + std::to_string(bv.byteLength) + " bytes)");
        }
        v.base = model_.buffers[size_t(bv.buffer)].data.data() + bv.byteOffset + a.byteOffset;
        return v;
    }

    // World-space positions of one primitive, each checked finite before and after the transform.
    void transformed_positions(int node, int mesh, size_t prim, int accessor, const glm::dmat4& m,
                               std::vector<sbvh::Vec3>& out) const {
        const std::string where = prim_label(mesh, prim);
        if (accessor < 0 || size_t(accessor) >= model_.accessors.size())
            fail(where + ": POSITION uses accessor " + std::to_string(accessor) + " but there are " +
                 std::to_string(model_.accessors.size()) + " accessors");
        const tinygltf::Accessor& a = model_.accessors[size_t(accessor)];
        if (a.type != TINYGLTF_TYPE_VEC3 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
            fail(where + ": POSITION accessor " + std::to_string(accessor) + " is " + type_name(a.type) +
                 " of component type " + component_type_name(a.componentType) +
                 "; only VEC3 of FLOAT is supported");
        const AccessorView v = view(accessor, 12, where);

        // An identity transform copies floats bit for bit (x * 1 + 0 would turn -0 into +0).
        const bool identity = m == glm::dmat4(1.0);
        out.resize(v.count);
        for (size_t i = 0; i < v.count; ++i) {
            float p[3] = {0.0f, 0.0f, 0.0f};
            if (v.base) std::memcpy(p, v.base + i * v.stride, 12);
            const sbvh::Vec3 local(p[0], p[1], p[2]);
            if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
                fail(where + ": POSITION " + std::to_string(i) + " of accessor " + std::to_string(accessor) +
                     " is not finite " + format_vec(local));
            if (identity) {
                out[i] = local;
                continue;
            }
            const glm::dvec4 w = m * glm::dvec4(double(p[0]), double(p[1]), double(p[2]), 1.0);
            const sbvh::Vec3 f(float(w.x), float(w.y), float(w.z));
            if (!std::isfinite(f.x) || !std::isfinite(f.y) || !std::isfinite(f.z))
                fail(where + " drawn by " + node_label(node) + ": POSITION " + std::to_string(i) +
                     " of accessor " + std::to_string(accessor) + " " + format_vec(local) +
                     " is not finite after the node transform " + format_vec(f));
            out[i] = f;
        }
    }

    // Vertex indices of one primitive (0..n-1 when it has none), each checked in range.
    void primitive_indices(int mesh, size_t prim, const tinygltf::Primitive& p, size_t vertex_count,
                           std::vector<uint32_t>& out) const {
        const std::string where = prim_label(mesh, prim);
        if (p.indices < 0) {
            if (vertex_count > std::numeric_limits<uint32_t>::max())
                fail(where + ": more than 2^32 vertices");
            out.resize(vertex_count);
            for (size_t i = 0; i < vertex_count; ++i) out[i] = uint32_t(i);
            return;
        }
        if (size_t(p.indices) >= model_.accessors.size())
            fail(where + ": indices use accessor " + std::to_string(p.indices) + " but there are " +
                 std::to_string(model_.accessors.size()) + " accessors");
        const tinygltf::Accessor& a = model_.accessors[size_t(p.indices)];
        size_t size = 0;
        switch (a.componentType) {
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: size = 1; break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: size = 2; break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: size = 4; break;
            default:
                fail(where + ": index accessor " + std::to_string(p.indices) + " has component type " +
                     component_type_name(a.componentType) +
                     "; only UNSIGNED_BYTE, UNSIGNED_SHORT and UNSIGNED_INT are supported");
        }
        if (a.type != TINYGLTF_TYPE_SCALAR)
            fail(where + ": index accessor " + std::to_string(p.indices) + " is " + type_name(a.type) +
                 ", not SCALAR");
        const AccessorView v = view(p.indices, size, where);
        out.resize(v.count);
        for (size_t i = 0; i < v.count; ++i) {
            uint32_t idx = 0;
            if (v.base) {
                const unsigned char* e = v.base + i * v.stride;
                if (size == 1) {
                    idx = e[0];
                } else if (size == 2) {
                    uint16_t s;
                    std::memcpy(&s, e, 2);
                    idx = s;
                } else {
                    std::memcpy(&idx, e, 4);
                }
            }
            if (idx >= vertex_count)
                fail(where + ": index " + std::to_string(i) + " of accessor " + std::to_string(p.indices) +
                     " is " + std::to_string(idx) + " but POSITION has " + std::to_string(vertex_count) +
                     " vertices");
            out[i] = idx;
        }
    }

    void draw_mesh(int node, int mesh, const glm::dmat4& world) {
        ++stats_.mesh_instances;
        const tinygltf::Mesh& m = model_.meshes[size_t(mesh)];
        for (size_t pi = 0; pi < m.primitives.size(); ++pi) {
            const tinygltf::Primitive& p = m.primitives[pi];
            const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
            if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE ||
                mode == TINYGLTF_MODE_LINE_LOOP || mode == TINYGLTF_MODE_LINE_STRIP) {
                ++stats_.skipped_primitives;
                continue;
            }
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
                mode != TINYGLTF_MODE_TRIANGLE_FAN)
                fail(prim_label(mesh, pi) + " has unsupported mode " + std::to_string(mode));
            if (p.extensions.count("KHR_draco_mesh_compression"))
                fail(prim_label(mesh, pi) + " is Draco-compressed, which this loader does not support");
            const auto pos = p.attributes.find("POSITION");
            if (pos == p.attributes.end()) fail(prim_label(mesh, pi) + " has no POSITION attribute");

            transformed_positions(node, mesh, pi, pos->second, world, positions_);
            primitive_indices(mesh, pi, p, positions_.size(), indices_);
            ++stats_.primitives;

            const std::vector<uint32_t>& ix = indices_;
            const size_t n = ix.size();
            check_room(node, mesh, pi, mode == TINYGLTF_MODE_TRIANGLES ? n / 3 : (n > 2 ? n - 2 : 0));
            auto emit = [&](uint32_t a, uint32_t b, uint32_t c) {
                sbvh::Triangle t;
                t.v[0] = positions_[a];
                t.v[1] = positions_[b];
                t.v[2] = positions_[c];
                soup_.push_back(t);
            };
            if (mode == TINYGLTF_MODE_TRIANGLES) {
                if (n % 3 != 0)
                    fail(prim_label(mesh, pi) + ": TRIANGLES with " + std::to_string(n) +
                         (p.indices >= 0 ? " indices" : " vertices") + ", not a multiple of 3");
                for (size_t i = 0; i < n; i += 3) emit(ix[i], ix[i + 1], ix[i + 2]);
            } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
                // glTF 2.0, 3.7.2.1: odd triangles swap their last two vertices to keep the winding.
                for (size_t i = 0; i + 2 < n; ++i) {
                    if (i % 2 == 0)
                        emit(ix[i], ix[i + 1], ix[i + 2]);
                    else
                        emit(ix[i], ix[i + 2], ix[i + 1]);
                }
            } else {
                // glTF 2.0, 3.7.2.1: p_i = {v_(i+1), v_(i+2), v_0}.
                for (size_t i = 0; i + 2 < n; ++i) emit(ix[i + 1], ix[i + 2], ix[0]);
            }
        }
    }

    // Before a primitive adds `count` triangles to the soup.
    void check_room(int node, int mesh, size_t prim, uint64_t count) const {
        if (count <= options_.max_triangles && soup_.size() <= options_.max_triangles - count) return;
        fail(node_label(node) + ", " + prim_label(mesh, prim) + ": would bring the scene to " +
             std::to_string(uint64_t(soup_.size()) + count) + " triangles, more than " +
             std::to_string(options_.max_triangles) + ", " + options_.max_triangles_why);
    }

    const std::string& path_;
    const tinygltf::Model& model_;
    const LoadOptions& options_;
    std::vector<char> on_path_;
    LoadStats stats_;
    sbvh::TriangleSoup soup_;
    std::vector<sbvh::Vec3> positions_;  // scratch, reused across primitives
    std::vector<uint32_t> indices_;
};

std::vector<unsigned char> read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw SceneError(path + ": cannot open file");
    const std::streamoff size = in.tellg();
    if (size < 0) throw SceneError(path + ": cannot read file");
    std::vector<unsigned char> bytes(static_cast<size_t>(size));
    in.seekg(0);
    if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
        throw SceneError(path + ": cannot read file");
    return bytes;
}

// tinygltf 2.7's own GLB checks let a BIN chunk claim 8 bytes past the end of the data, so
// the container is checked here first. Returns the length tinygltf may read.
size_t check_glb(const std::string& path, const unsigned char* bytes, size_t size) {
    if (size < 12)
        throw SceneError(path + ": truncated .glb: " + std::to_string(size) +
                         " bytes, shorter than the 12-byte header");
    const uint32_t version = read_u32(&bytes[4]);
    const uint32_t length = read_u32(&bytes[8]);
    if (version != 2)
        throw SceneError(path + ": GLB container version " + std::to_string(version) +
                         ", only version 2 is supported");
    if (length > size)
        throw SceneError(path + ": truncated .glb: header says " + std::to_string(length) +
                         " bytes but the file has " + std::to_string(size));
    size_t offset = 12;
    for (int chunk = 0; offset < length; ++chunk) {
        if (length - offset < 8)
            throw SceneError(path + ": truncated .glb: chunk " + std::to_string(chunk) + " header at byte " +
                             std::to_string(offset) + " runs past the end (" + std::to_string(length) +
                             " bytes)");
        const uint32_t chunk_length = read_u32(&bytes[offset]);
        const uint32_t chunk_type = read_u32(&bytes[offset + 4]);
        if (chunk == 0 && chunk_type != kGlbChunkJson)
            throw SceneError(path + ": GLB's first chunk is not JSON");
        if (chunk_length > length - offset - 8)
            throw SceneError(path + ": truncated .glb: chunk " + std::to_string(chunk) + " (" +
                             (chunk_type == kGlbChunkBin ? "BIN" : chunk_type == kGlbChunkJson ? "JSON" : "?") +
                             ", " + std::to_string(chunk_length) + " bytes at byte " + std::to_string(offset) +
                             ") runs past the end (" + std::to_string(length) + " bytes)");
        offset += 8 + size_t(chunk_length);
    }
    if (offset == 12) throw SceneError(path + ": truncated .glb: no JSON chunk");
    return length;
}

// What tinygltf may do with a URI when external files are off: nothing. A data: URI never
// reaches these (tinygltf decodes it itself).
bool no_file_exists(const std::string&, void*) { return false; }
std::string same_path(const std::string& path, void*) { return path; }
bool no_file_read(std::vector<unsigned char>*, std::string* err, const std::string& path, void*) {
    if (err) *err += "buffer \"" + path + "\" is an external file, which this load does not read\n";
    return false;
}
bool no_file_write(std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }

}  // namespace

Scene load_gltf(const std::string& path, const LoadOptions& options) {
    const std::vector<unsigned char> bytes = read_file(path);
    return load_gltf_from_memory(bytes.data(), bytes.size(), path, parent_dir(path), options);
}

Scene load_gltf_from_memory(const unsigned char* bytes, size_t size, const std::string& path,
                            const std::string& base_dir, const LoadOptions& options) {
    if (size > std::numeric_limits<unsigned int>::max())
        throw SceneError(path + ": file is larger than 4 GiB, which tinygltf cannot load");

    tinygltf::TinyGLTF gltf;
    gltf.SetImageLoader(&ignore_image, nullptr);
    if (!options.external_files) gltf.SetFsCallbacks({&no_file_exists, &same_path, &no_file_read, &no_file_write, nullptr});
    tinygltf::Model model;
    std::string err, warn;
    bool ok = false;
    if (size >= 4 && read_u32(bytes) == kGlbMagic) {
        const size_t length = check_glb(path, bytes, size);
        ok = gltf.LoadBinaryFromMemory(&model, &err, &warn, bytes, static_cast<unsigned int>(length), base_dir);
    } else {
        // A .gltf is JSON: after an optional UTF-8 byte order mark and whitespace, '{'.
        size_t start = 0;
        if (size >= 3 && bytes[0] == 0xEF && bytes[1] == 0xBB && bytes[2] == 0xBF) start = 3;
        size_t first = start;
        while (first < size && (bytes[first] == ' ' || bytes[first] == '\t' || bytes[first] == '\n' || bytes[first] == '\r'))
            ++first;
        if (first >= size || bytes[first] != '{')
            throw SceneError(path + ": not a glTF file (neither a GLB header nor a JSON object)");
        ok = gltf.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes + start),
                                      static_cast<unsigned int>(size - start), base_dir);
    }
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        throw SceneError(path + ": tinygltf: " + (err.empty() ? std::string("failed to load") : err));
    }
    return Loader(path, model, options).run();
}

}  // namespace scene
