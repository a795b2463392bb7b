// glTF loader: small files built here (JSON + .bin, or GLB) with hand-checked results, every
// rejected input's message, and the real scenes' drawn triangle counts.
#include "scene/scene.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sbvh::Vec3;

std::string tmp_dir() {
    const fs::path dir = fs::path(SBVH_TEST_TMP) / "scene_loader";
    fs::create_directories(dir);
    return dir.string();
}

void write_bytes(const std::string& path, const void* data, size_t size) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(static_cast<const char*>(data), std::streamsize(size));
    ASSERT_TRUE(out.good()) << path;
}

// Assembles a glTF document and its one binary buffer, then writes it as .gltf + .bin or
// as .glb. Helpers return the index of what they add.
struct GltfFile {
    json doc = {{"asset", {{"version", "2.0"}}}};
    std::vector<unsigned char> bin;

    int push(const char* array, json value) {
        doc[array].push_back(std::move(value));
        return int(doc[array].size()) - 1;
    }
    size_t append(const void* data, size_t size) {
        while (bin.size() % 4) bin.push_back(0);
        const size_t offset = bin.size();
        const unsigned char* c = static_cast<const unsigned char*>(data);
        bin.insert(bin.end(), c, c + size);
        return offset;
    }
    int view(size_t offset, size_t length, size_t stride = 0) {
        json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
        if (stride) v["byteStride"] = stride;
        return push("bufferViews", v);
    }
    int positions(const std::vector<Vec3>& p) {
        std::vector<float> f;
        for (const Vec3& v : p) f.insert(f.end(), {v.x, v.y, v.z});
        const size_t offset = append(f.data(), f.size() * 4);
        return push("accessors", {{"bufferView", view(offset, f.size() * 4)},
                                  {"componentType", 5126},
                                  {"count", p.size()},
                                  {"type", "VEC3"}});
    }
    template <typename T>
    int indices(const std::vector<T>& ix, int component_type) {
        const size_t offset = append(ix.data(), ix.size() * sizeof(T));
        return push("accessors", {{"bufferView", view(offset, ix.size() * sizeof(T))},
                                  {"componentType", component_type},
                                  {"count", ix.size()},
                                  {"type", "SCALAR"}});
    }
    static json primitive(int position, int index = -1, int mode = 4) {
        json p = {{"attributes", {{"POSITION", position}}}, {"mode", mode}};
        if (index >= 0) p["indices"] = index;
        return p;
    }
    int mesh(std::vector<json> primitives, const std::string& name = "") {
        json m = {{"primitives", primitives}};
        if (!name.empty()) m["name"] = name;
        return push("meshes", m);
    }
    int node(json n) { return push("nodes", std::move(n)); }
    void scene(std::vector<int> roots) {
        doc["scenes"] = json::array({{{"nodes", roots}}});
        doc["scene"] = 0;
    }

    // Writes name.gltf and, unless the buffer is empty, name.bin next to it.
    std::string gltf(const std::string& name) {
        const std::string dir = tmp_dir();
        if (!bin.empty()) {
            doc["buffers"] = json::array({{{"uri", name + ".bin"}, {"byteLength", bin.size()}}});
            write_bytes(dir + "/" + name + ".bin", bin.data(), bin.size());
        }
        const std::string text = doc.dump(1);
        const std::string path = dir + "/" + name + ".gltf";
        write_bytes(path, text.data(), text.size());
        return path;
    }
    // GLB bytes: header, JSON chunk, BIN chunk (glTF 2.0 "Binary glTF Layout").
    std::vector<unsigned char> glb_bytes() {
        json d = doc;
        if (!bin.empty()) d["buffers"] = json::array({{{"byteLength", bin.size()}}});
        std::string text = d.dump();
        while (text.size() % 4) text.push_back(' ');
        std::vector<unsigned char> b = bin;
        while (b.size() % 4) b.push_back(0);
        std::vector<unsigned char> out;
        auto u32 = [&](uint32_t v) {
            unsigned char c[4];
            std::memcpy(c, &v, 4);
            out.insert(out.end(), c, c + 4);
        };
        const uint32_t total = uint32_t(12 + 8 + text.size() + (b.empty() ? 0 : 8 + b.size()));
        u32(0x46546C67);
        u32(2);
        u32(total);
        u32(uint32_t(text.size()));
        u32(0x4E4F534A);
        out.insert(out.end(), text.begin(), text.end());
        if (!b.empty()) {
            u32(uint32_t(b.size()));
            u32(0x004E4942);
            out.insert(out.end(), b.begin(), b.end());
        }
        return out;
    }
    std::string glb(const std::string& name) {
        const std::vector<unsigned char> bytes = glb_bytes();
        const std::string path = tmp_dir() + "/" + name + ".glb";
        write_bytes(path, bytes.data(), bytes.size());
        return path;
    }
};

const std::vector<Vec3> kTri = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};

// One mesh of one triangle under the given node tree.
GltfFile one_triangle_file() {
    GltfFile f;
    f.mesh({GltfFile::primitive(f.positions(kTri))}, "tri");
    return f;
}

void expect_near(const Vec3& a, const Vec3& b, float eps = 1e-5f) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

void expect_triangle(const sbvh::Triangle& t, const Vec3& a, const Vec3& b, const Vec3& c) {
    expect_near(t.v[0], a);
    expect_near(t.v[1], b);
    expect_near(t.v[2], c);
}

// Loads path expecting a SceneError whose message contains the file name and every fragment.
void expect_error(const std::string& path, const std::vector<std::string>& fragments) {
    try {
        scene::load_gltf(path);
        ADD_FAILURE() << path << " loaded but should have been rejected";
    } catch (const scene::SceneError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find(fs::path(path).filename().string()), std::string::npos) << msg;
        for (const std::string& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
    }
}

const double kHalfSqrt2 = std::sqrt(0.5);

TEST(SceneLoader, TrsTransform) {
    GltfFile f = one_triangle_file();
    // Scale 2, then 90 degrees about +z, then translate by (10, 0, 0).
    f.scene({f.node({{"mesh", 0},
                     {"scale", {2, 2, 2}},
                     {"rotation", {0, 0, kHalfSqrt2, kHalfSqrt2}},
                     {"translation", {10, 0, 0}}})});
    const scene::Scene s = scene::load_gltf(f.gltf("trs"));
    ASSERT_EQ(s.triangles.size(), 1u);
    EXPECT_EQ(s.name, "trs");
    expect_triangle(s.triangles[0], {10, 0, 0}, {10, 2, 0}, {8, 0, 0});
}

TEST(SceneLoader, MatrixTransformNestedUnderTrs) {
    GltfFile f = one_triangle_file();
    // Child: column-major matrix that scales x by 3 and translates by (1, 2, 3).
    const int child = f.node({{"mesh", 0}, {"matrix", {3, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 2, 3, 1}}});
    // Parent: 90 degrees about +y (x -> -z, z -> x).
    const int parent = f.node({{"children", {child}}, {"rotation", {0, kHalfSqrt2, 0, kHalfSqrt2}}});
    f.scene({parent});
    const scene::Scene s = scene::load_gltf(f.gltf("matrix_nested"));
    ASSERT_EQ(s.triangles.size(), 1u);
    // Child space: (1,2,3), (4,2,3), (1,3,3); then rotate about y: (x, y, z) -> (z, y, -x).
    expect_triangle(s.triangles[0], {3, 2, -1}, {3, 2, -4}, {3, 3, -1});
}

TEST(SceneLoader, ThreeLevelTranslationsCompose) {
    GltfFile f = one_triangle_file();
    const int leaf = f.node({{"mesh", 0}, {"translation", {0, 0, 100}}});
    const int mid = f.node({{"children", {leaf}}, {"scale", {1, 10, 1}}});
    const int root = f.node({{"children", {mid}}, {"translation", {1, 0, 0}}});
    f.scene({root});
    const scene::Scene s = scene::load_gltf(f.glb("three_levels"));
    ASSERT_EQ(s.triangles.size(), 1u);
    expect_triangle(s.triangles[0], {1, 0, 100}, {2, 0, 100}, {1, 10, 100});
}

TEST(SceneLoader, InstancingDrawsAMeshOncePerNode) {
    GltfFile f = one_triangle_file();
    const int a = f.node({{"mesh", 0}});
    const int b = f.node({{"mesh", 0}, {"translation", {5, 0, 0}}});
    f.scene({a, b});
    const scene::Scene s = scene::load_gltf(f.gltf("instancing"));
    ASSERT_EQ(s.triangles.size(), 2u);
    EXPECT_EQ(s.stats.meshes, 1u);
    EXPECT_EQ(s.stats.mesh_instances, 2u);
    EXPECT_EQ(s.stats.primitives, 2u);
    expect_triangle(s.triangles[0], {0, 0, 0}, {1, 0, 0}, {0, 1, 0});
    expect_triangle(s.triangles[1], {5, 0, 0}, {6, 0, 0}, {5, 1, 0});
}

// A file may draw one mesh from many nodes: a scene past LoadOptions::max_triangles is refused
// as the primitive that passes it is read, naming the node, the primitive and the reason.
TEST(SceneLoader, ASceneThatDrawsPastItsTriangleLimitIsRefused) {
    GltfFile f = one_triangle_file();
    std::vector<int> nodes;
    for (int i = 0; i < 5; ++i) nodes.push_back(f.node({{"mesh", 0}, {"translation", {double(i), 0, 0}}}));
    f.scene(nodes);
    const std::string path = f.gltf("instanced_five");
    scene::LoadOptions options;
    options.max_triangles = 5;
    EXPECT_EQ(scene::load_gltf(path, options).triangles.size(), 5u);  // at the limit: loads
    options.max_triangles = 4;
    options.max_triangles_why = "the test's reason";
    try {
        scene::load_gltf(path, options);
        ADD_FAILURE() << "a scene of 5 triangles loaded with a limit of 4";
    } catch (const scene::SceneError& e) {
        const std::string m = e.what();
        for (const std::string& part : {std::string("instanced_five"), "node " + std::to_string(nodes.back()),
                                        std::string("mesh 0"), std::string("primitive 0"), std::string("5 triangles"),
                                        std::string("more than 4"), std::string("the test's reason")})
            EXPECT_NE(m.find(part), std::string::npos) << part << " in: " << m;
    }
}

TEST(SceneLoader, DefaultSceneIsTheOneDrawn) {
    GltfFile f = one_triangle_file();
    const int a = f.node({{"mesh", 0}});
    const int b = f.node({{"mesh", 0}, {"translation", {0, 0, 7}}});
    f.doc["scenes"] = json::array({{{"nodes", {a}}}, {{"nodes", {b}}}});
    f.doc["scene"] = 1;
    const scene::Scene s = scene::load_gltf(f.gltf("default_scene"));
    ASSERT_EQ(s.triangles.size(), 1u);
    EXPECT_EQ(s.triangles[0].v[0].z, 7.0f);
}

TEST(SceneLoader, WithoutScenesEveryRootNodeIsDrawn) {
    GltfFile f = one_triangle_file();
    const int child = f.node({{"mesh", 0}, {"translation", {0, 3, 0}}});
    f.node({{"mesh", 0}, {"children", {child}}});
    f.node({{"mesh", 0}, {"translation", {0, 0, -2}}});
    const scene::Scene s = scene::load_gltf(f.gltf("no_scenes"));
    EXPECT_EQ(s.triangles.size(), 3u);  // the child once, through its parent
}

TEST(SceneLoader, LongNodeChainDoesNotOverflowTheStack) {
    GltfFile f = one_triangle_file();
    const int depth = 100000;
    json nodes = json::array();
    for (int i = 0; i < depth; ++i) {
        json n = {{"translation", {0, 0, 1}}};
        if (i + 1 < depth) n["children"] = {i + 1};
        else n["mesh"] = 0;
        nodes.push_back(std::move(n));
    }
    f.doc["nodes"] = std::move(nodes);
    f.scene({0});
    const scene::Scene s = scene::load_gltf(f.glb("long_chain"));
    ASSERT_EQ(s.triangles.size(), 1u);
    EXPECT_EQ(s.triangles[0].v[0].z, float(depth));
}

TEST(SceneLoader, IdentityTransformKeepsFloatBits) {
    GltfFile f;
    f.mesh({GltfFile::primitive(f.positions({{-0.0f, 1e-40f, 3.4e38f}, {1, 0, 0}, {0, 1, 0}}))});
    f.scene({f.node({{"mesh", 0}})});
    const scene::Scene s = scene::load_gltf(f.glb("identity_bits"));
    ASSERT_EQ(s.triangles.size(), 1u);
    EXPECT_TRUE(std::signbit(s.triangles[0].v[0].x));
    EXPECT_EQ(s.triangles[0].v[0].y, 1e-40f);
    EXPECT_EQ(s.triangles[0].v[0].z, 3.4e38f);
}

const std::vector<Vec3> kStrip = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1, 0}, {2, 0, 0}};

TEST(SceneLoader, TriangleStripNonIndexed) {
    GltfFile f;
    f.mesh({GltfFile::primitive(f.positions(kStrip), -1, 5)});
    f.scene({f.node({{"mesh", 0}})});
    const scene::Scene s = scene::load_gltf(f.gltf("strip"));
    ASSERT_EQ(s.triangles.size(), 3u);
    // glTF: p_i = {v_i, v_(i+1+i%2), v_(i+2-i%2)}.
    expect_triangle(s.triangles[0], kStrip[0], kStrip[1], kStrip[2]);
    expect_triangle(s.triangles[1], kStrip[1], kStrip[3], kStrip[2]);
    expect_triangle(s.triangles[2], kStrip[2], kStrip[3], kStrip[4]);
}

TEST(SceneLoader, TriangleStripIndexedU16) {
    GltfFile f;
    const int p = f.positions(kStrip);
    f.mesh({GltfFile::primitive(p, f.indices<uint16_t>({4, 3, 2, 1}, 5123), 5)});
    f.scene({f.node({{"mesh", 0}})});
    const scene::Scene s = scene::load_gltf(f.glb("strip_indexed"));
    ASSERT_EQ(s.triangles.size(), 2u);
    expect_triangle(s.triangles[0], kStrip[4], kStrip[3], kStrip[2]);
    expect_triangle(s.triangles[1], kStrip[3], kStrip[1], kStrip[2]);
}

const std::vector<Vec3> kFan = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {-1, 1, 0}};

TEST(SceneLoader, TriangleFanNonIndexed) {
    GltfFile f;
    f.mesh({GltfFile::primitive(f.positions(kFan), -1, 6)});
    f.scene({f.node({{"mesh", 0}})});
    const scene::Scene s = scene::load_gltf(f.gltf("fan"));
    ASSERT_EQ(s.triangles.size(), 3u);
    // glTF: p_i = {v_(i+1), v_(i+2), v_0}.
    expect_triangle(s.triangles[0], kFan[1], kFan[2], kFan[0]);
    expect_triangle(s.triangles[1], kFan[2], kFan[3], kFan[0]);
    expect_triangle(s.triangles[2], kFan[3], kFan[4], kFan[0]);
}

TEST(SceneLoader, TriangleFanIndexedU8) {
    GltfFile f;
    const int p = f.positions(kFan);
    f.mesh({GltfFile::primitive(p, f.indices<uint8_t>({4, 0, 1, 2}, 5121), 6)});
    f.scene({f.node({{"mesh", 0}})});
    const scene::Scene s = scene::load_gltf(f.gltf("fan_indexed"));
    ASSERT_EQ(s.triangles.size(), 2u);
    expect_triangle(s.triangles[0], kFan[0], kFan[1], kFan[4]);
    expect_triangle(s.triangles[1], kFan[1], kFan[2], kFan[4]);
}

TEST(SceneLoader, IndexedTrianglesU32AndDegenerateKept) {
    GltfFile f;
    const int p = f.positions(kFan);
    // The second triangle repeats an index: zero area, still valid input.
    f.mesh({GltfFile::primitive(p, f.indices<uint32_t>({0, 1, 2, 3, 3, 4}, 5125))});
    f.scene({f.node({{"mesh", 0}})});
    const scene::Scene s = scene::load_gltf(f.gltf("indexed_u32"));
    ASSERT_EQ(s.triangles.size(), 2u);
    expect_triangle(s.triangles[0], kFan[0], kFan[1], kFan[2]);
    expect_triangle(s.triangles[1], kFan[3], kFan[3], kFan[4]);
}

TEST(SceneLoader, InterleavedStrideAndAccessorOffset) {
    GltfFile f;
    // Vertex = position + a 3-float "normal"; the accessor starts one vertex in.
    std::vector<float> data;
    const std::vector<Vec3> p = {{9, 9, 9}, {1, 2, 3}, {4, 5, 6}, {7, 8, 9}};
    for (const Vec3& v : p) data.insert(data.end(), {v.x, v.y, v.z, 0.f, 0.f, 1.f});
    const size_t offset = f.append(data.data(), data.size() * 4);
    const int view = f.view(offset, data.size() * 4, 24);
    const int acc = f.push("accessors", {{"bufferView", view}, {"byteOffset", 24}, {"componentType", 5126},
                                         {"count", 3}, {"type", "VEC3"}});
    f.mesh({GltfFile::primitive(acc)});
    f.scene({f.node({{"mesh", 0}})});
    const scene::Scene s = scene::load_gltf(f.glb("interleaved"));
    ASSERT_EQ(s.triangles.size(), 1u);
    expect_triangle(s.triangles[0], p[1], p[2], p[3]);
}

TEST(SceneLoader, PointsAndLinesAreCountedAndSkipped) {
    GltfFile f;
    const int p = f.positions(kStrip);
    const int three = f.indices<uint16_t>({0, 1, 2}, 5123);
    f.mesh({GltfFile::primitive(p, -1, 0), GltfFile::primitive(p, -1, 1), GltfFile::primitive(p, -1, 2),
            GltfFile::primitive(p, -1, 3), GltfFile::primitive(p, three, 4)});
    f.scene({f.node({{"mesh", 0}})});
    const scene::Scene s = scene::load_gltf(f.gltf("points_lines"));
    EXPECT_EQ(s.triangles.size(), 1u);
    EXPECT_EQ(s.stats.skipped_primitives, 4u);
    EXPECT_EQ(s.stats.primitives, 1u);
}

TEST(SceneLoader, MissingTextureImageStillLoads) {
    GltfFile f = one_triangle_file();
    f.scene({f.node({{"mesh", 0}})});
    f.doc["images"] = json::array({{{"uri", "no_such_texture.png"}}, {{"uri", "also%20missing.jpg"}}});
    f.doc["textures"] = json::array({{{"source", 0}}, {{"source", 1}}});
    f.doc["materials"] = json::array({{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}});
    f.doc["meshes"][0]["primitives"][0]["material"] = 0;
    const scene::Scene s = scene::load_gltf(f.gltf("missing_texture"));
    EXPECT_EQ(s.triangles.size(), 1u);
}

TEST(SceneLoader, ExistingButUndecodableImageIsNotDecoded) {
    GltfFile f = one_triangle_file();
    f.scene({f.node({{"mesh", 0}})});
    const std::string garbage = "this is not a PNG";
    write_bytes(tmp_dir() + "/garbage.png", garbage.data(), garbage.size());
    f.doc["images"] = json::array({{{"uri", "garbage.png"}}});
    const scene::Scene s = scene::load_gltf(f.gltf("garbage_texture"));
    EXPECT_EQ(s.triangles.size(), 1u);
}

std::string base64(const std::vector<unsigned char>& bytes) {
    static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const uint32_t b0 = bytes[i], b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0,
                       b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
        const uint32_t v = (b0 << 16) | (b1 << 8) | b2;
        out += digits[(v >> 18) & 63];
        out += digits[(v >> 12) & 63];
        out += i + 1 < bytes.size() ? digits[(v >> 6) & 63] : '=';
        out += i + 2 < bytes.size() ? digits[v & 63] : '=';
    }
    return out;
}

TEST(SceneLoader, EmbeddedDataUriBuffer) {
    GltfFile f = one_triangle_file();
    f.scene({f.node({{"mesh", 0}, {"translation", {0, 0, -1}}})});
    f.doc["buffers"] = json::array(
        {{{"uri", "data:application/octet-stream;base64," + base64(f.bin)}, {"byteLength", f.bin.size()}}});
    const std::string text = f.doc.dump();
    const std::string path = tmp_dir() + "/data_uri.gltf";
    write_bytes(path, text.data(), text.size());
    const scene::Scene s = scene::load_gltf(path);
    ASSERT_EQ(s.triangles.size(), 1u);
    expect_triangle(s.triangles[0], {0, 0, -1}, {1, 0, -1}, {0, 1, -1});
}

// --- rejected input -------------------------------------------------------------------------

TEST(SceneLoaderErrors, IndexOutOfRange) {
    GltfFile f;
    const int p = f.positions(kTri);
    const int ix = f.indices<uint16_t>({0, 1, 7}, 5123);
    f.mesh({GltfFile::primitive(p), GltfFile::primitive(p, ix)}, "body");
    f.scene({f.node({{"mesh", 0}})});
    expect_error(f.gltf("bad_index"),
                 {"mesh 0 \"body\" primitive 1", "index 2 of accessor 1 is 7 but POSITION has 3 vertices"});
}

TEST(SceneLoaderErrors, NaNPosition) {
    GltfFile f;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    f.mesh({GltfFile::primitive(f.positions({{0, 0, 0}, {nan, 0, 0}, {0, 1, 0}}))}, "wing");
    f.scene({f.node({{"mesh", 0}})});
    expect_error(f.glb("nan_position"), {"mesh 0 \"wing\" primitive 0", "POSITION 1 of accessor 0", "not finite"});
}

TEST(SceneLoaderErrors, InfAfterTransform) {
    GltfFile f;
    f.mesh({GltfFile::primitive(f.positions({{0, 0, 0}, {1e30f, 0, 0}, {0, 1, 0}}))}, "far");
    f.scene({f.node({{"mesh", 0}, {"name", "blowup"}, {"scale", {1e10, 1, 1}}})});
    expect_error(f.gltf("inf_after_transform"),
                 {"mesh 0 \"far\" primitive 0", "node 0 \"blowup\"", "POSITION 1", "after the node transform"});
}

TEST(SceneLoaderErrors, EmptyScene) {
    GltfFile f = one_triangle_file();
    f.scene({});
    expect_error(f.gltf("empty_scene"), {"no triangles"});

    GltfFile points;
    points.mesh({GltfFile::primitive(points.positions(kTri), -1, 0)});
    points.scene({points.node({{"mesh", 0}})});
    expect_error(points.glb("only_points"), {"no triangles", "1 points/lines primitives skipped"});
}

TEST(SceneLoaderErrors, TruncatedGlb) {
    GltfFile f = one_triangle_file();
    f.scene({f.node({{"mesh", 0}})});
    std::vector<unsigned char> bytes = f.glb_bytes();
    const std::string path = tmp_dir() + "/truncated.glb";
    write_bytes(path, bytes.data(), bytes.size() - 10);
    expect_error(path, {"truncated .glb", std::to_string(bytes.size() - 10)});
    write_bytes(path, bytes.data(), 8);
    expect_error(path, {"truncated .glb"});

    // Header length patched to match the cut, so only the chunk table is wrong.
    const uint32_t cut = uint32_t(bytes.size() - 12);
    std::memcpy(&bytes[8], &cut, 4);
    write_bytes(path, bytes.data(), cut);
    expect_error(path, {"truncated .glb", "chunk 1 (BIN"});
}

TEST(SceneLoaderErrors, NotAGltfFile) {
    const std::string path = tmp_dir() + "/noise.glb";
    const unsigned char noise[] = {0x89, 'P', 'N', 'G', 13, 10, 26, 10, 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
    write_bytes(path, noise, sizeof noise);
    expect_error(path, {"not a glTF file"});

    const std::string not_gltf_json = tmp_dir() + "/not_gltf.gltf";
    const std::string text = "{\"hello\": \"world\"}";
    write_bytes(not_gltf_json, text.data(), text.size());
    expect_error(not_gltf_json, {"tinygltf"});

    expect_error(tmp_dir() + "/does_not_exist.glb", {"cannot open"});
}

TEST(SceneLoaderErrors, MissingBin) {
    GltfFile f = one_triangle_file();
    f.scene({f.node({{"mesh", 0}})});
    const std::string path = f.gltf("missing_bin");
    fs::remove(tmp_dir() + "/missing_bin.bin");
    expect_error(path, {"missing_bin.bin", "not found"});
}

TEST(SceneLoaderErrors, MissingPosition) {
    GltfFile f;
    const int p = f.positions(kTri);
    f.mesh({GltfFile::primitive(p), {{"attributes", {{"NORMAL", p}}}, {"mode", 4}}}, "hull");
    f.scene({f.node({{"mesh", 0}})});
    expect_error(f.glb("missing_position"), {"mesh 0 \"hull\" primitive 1", "no POSITION attribute"});
}

TEST(SceneLoaderErrors, AccessorOutOfBufferBounds) {
    GltfFile f = one_triangle_file();
    f.doc["accessors"][0]["count"] = 4;  // 48 bytes from a 36-byte view
    f.scene({f.node({{"mesh", 0}})});
    expect_error(f.gltf("accessor_bounds"), {"mesh 0 \"tri\" primitive 0", "accessor 0", "runs past the end of bufferView 0"});

    GltfFile g = one_triangle_file();
    g.doc["bufferViews"][0]["byteOffset"] = 4;  // view past its buffer
    g.scene({g.node({{"mesh", 0}})});
    expect_error(g.glb("view_bounds"), {"bufferView 0", "runs past the end of buffer 0"});
}

TEST(SceneLoaderErrors, UnsupportedComponentTypes) {
    GltfFile f = one_triangle_file();
    f.doc["accessors"][0]["componentType"] = 5122;  // quantized SHORT positions
    f.scene({f.node({{"mesh", 0}})});
    expect_error(f.gltf("short_positions"), {"POSITION accessor 0", "SHORT", "only VEC3 of FLOAT"});

    GltfFile g;
    const int p = g.positions(kTri);
    const int ix = g.indices<float>({0, 1, 2}, 5126);
    g.mesh({GltfFile::primitive(p, ix)});
    g.scene({g.node({{"mesh", 0}})});
    expect_error(g.gltf("float_indices"), {"mesh 0 primitive 0", "index accessor 1", "FLOAT"});
}

TEST(SceneLoaderErrors, SparseAccessorRejected) {
    GltfFile f = one_triangle_file();
    const uint16_t idx = 0;
    const float val[3] = {5, 5, 5};
    const int iv = f.view(f.append(&idx, 2), 2);
    const int vv = f.view(f.append(val, 12), 12);
    f.doc["accessors"][0]["sparse"] = {{"count", 1},
                                       {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                       {"values", {{"bufferView", vv}}}};
    f.scene({f.node({{"mesh", 0}})});
    expect_error(f.gltf("sparse"), {"accessor 0 is sparse"});
}

TEST(SceneLoaderErrors, TrianglesNotMultipleOfThree) {
    GltfFile f;
    const int p = f.positions(kStrip);
    f.mesh({GltfFile::primitive(p, f.indices<uint16_t>({0, 1, 2, 3}, 5123))});
    f.scene({f.node({{"mesh", 0}})});
    expect_error(f.gltf("not_multiple_of_3"), {"mesh 0 primitive 0", "not a multiple of 3"});
}

TEST(SceneLoaderErrors, NodeCycle) {
    GltfFile f = one_triangle_file();
    f.node({{"mesh", 0}, {"children", {1}}});
    f.node({{"children", {0}}});
    f.scene({0});
    expect_error(f.gltf("cycle"), {"cycle"});
}

// --- real scenes ----------------------------------------------------------------------------

void expect_real_scene(const std::string& relative, size_t triangles, scene::LoadStats* stats = nullptr) {
    const fs::path dir = SBVH_SHARED_SCENES;
    if (!fs::is_directory(dir)) GTEST_SKIP() << SBVH_SHARED_SCENES << ": ../shared/scenes absent";
    const scene::Scene s = scene::load_gltf((dir / relative).string());
    EXPECT_EQ(s.triangles.size(), triangles);
    for (const sbvh::Triangle& t : s.triangles) ASSERT_TRUE(t.is_finite());
    if (stats) *stats = s.stats;
}

TEST(RealScenes, Dragon) { expect_real_scene("dragon.glb", 871414); }
TEST(RealScenes, Armadillo) { expect_real_scene("armadillo.glb", 86482); }
TEST(RealScenes, Bunny) { expect_real_scene("bunny.glb", 69451); }
TEST(RealScenes, EngineInstancedThroughNodeTree) {
    scene::LoadStats stats;
    expect_real_scene("engine.glb", 121496, &stats);  // 75,730 stored
    if (IsSkipped()) return;
    EXPECT_EQ(stats.meshes, 29u);
    EXPECT_GT(stats.mesh_instances, stats.meshes);
}
TEST(RealScenes, FlightHelmetWithoutItsTextures) { expect_real_scene("flight-helmet/FlightHelmet.gltf", 94722); }

}  // namespace
