// Procedural scenes: determinism (also across compilers, through golden hashes), sizes,
// the property each stiff case exists for, and the GLB round trip.
#include "scene/generators.h"
#include "scene/scene.h"
#include "temp_files.h"
#include "util/hash.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

namespace {

namespace fs = std::filesystem;
using sbvh::Triangle;
using sbvh::TriangleSoup;
using sbvh::Vec3;

std::string tmp_dir() {
    // A folder of its own per test: ctest runs the tests of this file as concurrent processes.
    const fs::path dir = fs::path(SBVH_TEST_TMP) / "generators" /
                         ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(dir);
    return dir.string();
}

bool bitwise_equal(const TriangleSoup& a, const TriangleSoup& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Triangle)) == 0;
}

// FNV-1a over the float bits (little-endian hosts).
uint64_t hash(const TriangleSoup& s) {
    util::Fnv1a h;
    h.add(s.data(), s.size() * sizeof(Triangle));
    return h.value();
}

bool same_point(const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

// Twice the area, in double from the float vertices: exact zero for exactly collinear points
// with small integer coordinates.
double area2(const Triangle& t) {
    const double ax = double(t.v[1].x) - t.v[0].x, ay = double(t.v[1].y) - t.v[0].y, az = double(t.v[1].z) - t.v[0].z;
    const double bx = double(t.v[2].x) - t.v[0].x, by = double(t.v[2].y) - t.v[0].y, bz = double(t.v[2].z) - t.v[0].z;
    const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
    return std::sqrt(cx * cx + cy * cy + cz * cz);
}

float extent(const Triangle& t) {
    const sbvh::Bounds b = t.bounds();
    return std::max({b.hi.x - b.lo.x, b.hi.y - b.lo.y, b.hi.z - b.lo.z});
}

float max_abs_coord(const TriangleSoup& s) {
    float m = 0;
    for (const Triangle& t : s)
        for (const Vec3& p : t.v) m = std::max({m, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    return m;
}

sbvh::Bounds bounds(const TriangleSoup& s) {
    sbvh::Bounds b;
    for (const Triangle& t : s) b.grow(t.bounds());
    return b;
}

// Small sizes for the two big kinds, the defaults for the stiff ones.
uint64_t test_size(const std::string& kind) {
    return kind == "hairball" || kind == "interior" ? 10000 : 0;
}

TEST(Generators, KindsAreListedAndUnknownKindsRejected) {
    const std::vector<std::string> kinds = scene::generator_kinds();
    for (const char* k : {"hairball", "interior", "copies", "degenerate", "coplanar", "huge", "tiny", "far",
                          "far_collapsed", "mixed_scales", "spanning", "single"})
        EXPECT_NE(std::find(kinds.begin(), kinds.end(), k), kinds.end()) << k;
    try {
        scene::generate("teapot", 1, 10);
        FAIL() << "unknown kind accepted";
    } catch (const std::invalid_argument& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("teapot"), std::string::npos) << msg;
        for (const std::string& k : kinds) EXPECT_NE(msg.find(k), std::string::npos) << msg;
    }
}

TEST(Generators, SameSeedSameBitsDifferentSeedDifferent) {
    for (const std::string& kind : scene::generator_kinds()) {
        const uint64_t n = test_size(kind);
        const TriangleSoup a = scene::generate(kind, 7, n);
        const TriangleSoup b = scene::generate(kind, 7, n);
        const TriangleSoup c = scene::generate(kind, 8, n);
        ASSERT_FALSE(a.empty()) << kind;
        EXPECT_TRUE(bitwise_equal(a, b)) << kind;
        EXPECT_FALSE(bitwise_equal(a, c)) << kind;
        for (const Triangle& t : a) ASSERT_TRUE(t.is_finite()) << kind;
    }
}

// Bits of every kind at seed 1. They pin determinism across compilers and C++ libraries: a
// gcc and a clang build must both pass. Update them only when a generator changes on purpose
// (and then regenerate scenes/manifest.json's triangle counts).
TEST(Generators, GoldenHashes) {
    const std::pair<const char*, uint64_t> golden[] = {
        {"hairball", 0xb402c6ce2ff38a43ull},      {"interior", 0x6896310a44b36ebcull},
        {"copies", 0xd35f939eec6f2cb5ull},        {"degenerate", 0xd915391d75436db0ull},
        {"coplanar", 0x622711df15b16d4full},      {"huge", 0xa1c56b9c40a7edc9ull},
        {"tiny", 0x9c5ec4b235612d2eull},          {"far", 0xb76b87b1e061fb3full},
        {"far_collapsed", 0xaf5279d196b01515ull}, {"mixed_scales", 0x92d727b4c0865928ull},
        {"spanning", 0x5db1a9cef9a5845dull},      {"single", 0xaff0e3c2912143e7ull},
    };
    for (const auto& [kind, expected] : golden) {
        const TriangleSoup s = scene::generate(kind, 1, test_size(kind));
        EXPECT_EQ(hash(s), expected) << kind << " hash 0x" << std::hex << hash(s);
    }
}

TEST(Generators, HairballCountNearTarget) {
    for (uint64_t target : {1000ull, 10000ull, 200000ull, 3000000ull}) {
        const TriangleSoup s = scene::hairball(1, target);
        EXPECT_LE(std::abs(double(s.size()) - double(target)), 12.0) << target;
        if (target == 3000000) continue;  // bounds below checked on the smaller ones
        // Inside (about) the unit ball, and thin: every triangle is much smaller than the ball.
        const sbvh::Bounds b = bounds(s);
        EXPECT_LT(b.hi.x, 1.3f);
        EXPECT_GT(b.lo.x, -1.3f);
        for (const Triangle& t : s) ASSERT_LT(extent(t), 0.2f);
    }
}

TEST(Generators, InteriorCountEqualsTarget) {
    for (uint64_t target : {10000ull, 100000ull, 100001ull, 250000ull}) EXPECT_EQ(scene::interior(3, target).size(), target);
    // Below the fixed structure the hall is still whole.
    const TriangleSoup small = scene::interior(3, 100);
    EXPECT_GT(small.size(), 1000u);
    EXPECT_LT(small.size(), 10000u);
}

TEST(Generators, InteriorHasLongSlivers) {
    // Floor, walls and trims span the 60 m hall: spatial splits matter.
    const TriangleSoup s = scene::interior(1, 10000);
    size_t slivers = 0;
    for (const Triangle& t : s)
        if (extent(t) >= 50.0f && area2(t) / (double(extent(t)) * extent(t)) < 0.1) ++slivers;
    EXPECT_GE(slivers, 20u);
    const sbvh::Bounds b = bounds(s);
    EXPECT_FLOAT_EQ(b.lo.y, 0.0f);
    EXPECT_NEAR(b.hi.x - b.lo.x, 60.0f, 1e-3f);
}

TEST(StiffScenes, Copies) {
    const TriangleSoup s = scene::copies(1, 0);
    ASSERT_EQ(s.size(), 1000u);
    for (const Triangle& t : s) ASSERT_EQ(std::memcmp(&t, &s[0], sizeof t), 0);
    EXPECT_GT(area2(s[0]), 0.0);
}

TEST(StiffScenes, Degenerate) {
    const TriangleSoup s = scene::degenerate(1, 0);
    size_t points = 0, collinear = 0, proper = 0;
    for (const Triangle& t : s) {
        if (same_point(t.v[0], t.v[1]) && same_point(t.v[1], t.v[2]))
            ++points;
        else if (area2(t) == 0.0)
            ++collinear;
        else
            ++proper;
    }
    EXPECT_EQ(points + collinear + proper, s.size());
    EXPECT_GE(points, s.size() / 4);
    EXPECT_GE(collinear, s.size() / 4);
    EXPECT_GE(proper, s.size() / 4);
    EXPECT_GE(points + collinear, s.size() / 2);
}

TEST(StiffScenes, CoplanarAllZeroZ) {
    const TriangleSoup s = scene::coplanar(1, 0);
    ASSERT_GE(s.size(), 1000u);
    for (const Triangle& t : s) {
        for (const Vec3& p : t.v) ASSERT_EQ(p.z, 0.0f);
        ASSERT_GT(area2(t), 0.0);
    }
}

TEST(StiffScenes, HugeCoordinates) {
    const TriangleSoup s = scene::huge(1, 0);
    const float m = max_abs_coord(s);
    EXPECT_GT(m, 1e29f);
    EXPECT_LT(m, 1e31f);
    // Float products of these extents overflow; the double area of Bounds does not.
    const sbvh::Bounds b = bounds(s);
    EXPECT_TRUE(std::isinf((b.hi.x - b.lo.x) * (b.hi.y - b.lo.y)));
    EXPECT_TRUE(std::isfinite(b.area()));
    EXPECT_GT(b.area(), 0.0);
}

TEST(StiffScenes, TinyCoordinates) {
    const TriangleSoup s = scene::tiny(1, 0);
    const float m = max_abs_coord(s);
    EXPECT_GT(m, 1e-31f);
    EXPECT_LT(m, 1e-29f);
    for (const Triangle& t : s)
        for (const Vec3& p : t.v) ASSERT_TRUE(std::isnormal(p.x) && std::isnormal(p.y) && std::isnormal(p.z));
    // Float products of these extents underflow; the double area of Bounds does not.
    const sbvh::Bounds b = bounds(s);
    EXPECT_EQ((b.hi.x - b.lo.x) * (b.hi.y - b.lo.y), 0.0f);
    EXPECT_GT(b.area(), 0.0);
}

TEST(StiffScenes, FarKeepsItsShape) {
    const TriangleSoup s = scene::far(1, 0);
    ASSERT_GE(s.size(), 500u);
    for (const Triangle& t : s) {
        for (const Vec3& p : t.v)
            for (float c : {p.x, p.y, p.z}) ASSERT_NEAR(c, 1e7f, 600.0f);
        ASSERT_FALSE(same_point(t.v[0], t.v[1]) || same_point(t.v[1], t.v[2]) || same_point(t.v[0], t.v[2]));
        ASSERT_GT(area2(t), 0.0);
    }
}

TEST(StiffScenes, FarCollapsedReallyCollapses) {
    const TriangleSoup s = scene::far_collapsed(1, 0);
    size_t collapsed = 0;
    for (const Triangle& t : s) {
        for (const Vec3& p : t.v)
            for (float c : {p.x, p.y, p.z}) ASSERT_NEAR(c, 1e7f, 4.0f);
        if (same_point(t.v[0], t.v[1]) || same_point(t.v[1], t.v[2]) || same_point(t.v[0], t.v[2])) ++collapsed;
    }
    EXPECT_GE(collapsed, s.size() / 4);
}

TEST(StiffScenes, MixedScales) {
    const TriangleSoup s = scene::mixed_scales(1, 0);
    float lo = std::numeric_limits<float>::infinity(), hi = 0;
    for (const Triangle& t : s) {
        ASSERT_GT(area2(t), 0.0);
        lo = std::min(lo, extent(t));
        hi = std::max(hi, extent(t));
    }
    EXPECT_LT(lo, 1e-5f);
    EXPECT_GT(hi, 5e5f);
    EXPECT_GT(double(hi) / lo, 1e11);
}

TEST(StiffScenes, SpanningSliversCrossTheScene) {
    const TriangleSoup s = scene::spanning(1, 0);
    const sbvh::Bounds all = bounds(s);
    size_t spanning = 0;
    for (const Triangle& t : s) {
        const sbvh::Bounds b = t.bounds();
        const bool spans = b.hi.x - b.lo.x > 0.9f * (all.hi.x - all.lo.x) &&
                           b.hi.y - b.lo.y > 0.9f * (all.hi.y - all.lo.y) &&
                           b.hi.z - b.lo.z > 0.9f * (all.hi.z - all.lo.z);
        if (spans)
            ++spanning;
        else
            ASSERT_LT(extent(t), 0.05f);
    }
    EXPECT_EQ(spanning, 16u);
}

TEST(StiffScenes, Single) {
    const TriangleSoup s = scene::single(1, 0);
    ASSERT_EQ(s.size(), 1u);
    EXPECT_GT(area2(s[0]), 0.0);
}

// scenes/manifest.json records what each generated scene's generator produces; this keeps
// it honest when a generator changes.
TEST(Manifest, GeneratedCountsMatchTheGenerators) {
    std::ifstream in(std::string(SBVH_SOURCE_DIR) + "/scenes/manifest.json");
    ASSERT_TRUE(in.good());
    const nlohmann::json manifest = nlohmann::json::parse(in);
    size_t generated = 0;
    for (const nlohmann::json& s : manifest.at("scenes")) {
        const std::string name = s.at("name");
        const std::string source = s.at("source");
        if (source == "fetch") {
            EXPECT_TRUE(s.at("url").is_null()) << name;
            continue;
        }
        const nlohmann::json& camera = s.at("camera");
        EXPECT_EQ(camera.at("eye").size(), 3u) << name;
        EXPECT_EQ(camera.at("target").size(), 3u) << name;
        EXPECT_EQ(camera.at("up").size(), 3u) << name;
        EXPECT_GT(camera.at("fov_deg").get<double>(), 0.0) << name;
        // An on-demand scene (12.8M triangles) is left to scripts/scenes.py generate, which
        // refuses to stamp a file whose count differs from the manifest's.
        if (source != "generated" || s.value("on_demand", false)) continue;
        ++generated;
        const nlohmann::json& g = s.at("generator");
        EXPECT_EQ(s.at("path").get<std::string>(), "scenes/generated/" + name + ".glb");
        const TriangleSoup soup = scene::generate(g.at("kind"), g.at("seed"), g.at("triangles"));
        EXPECT_EQ(soup.size(), s.at("triangles").get<size_t>()) << name;
    }
    EXPECT_GE(generated, scene::generator_kinds().size());
}

TEST(WriteGlb, RoundTripIsBitwiseExact) {
    for (const std::string& kind : scene::generator_kinds()) {
        const TriangleSoup s = scene::generate(kind, 5, test_size(kind));
        const std::string path = tmp_dir() + "/" + kind + ".glb";
        scene::write_glb(path, s);
        EXPECT_TRUE(leftover_temporaries(tmp_dir()).empty());
        const scene::Scene loaded = scene::load_gltf(path);
        EXPECT_TRUE(bitwise_equal(loaded.triangles, s)) << kind;
    }
}

TEST(WriteGlb, SignedZeroAndSubnormalsSurvive) {
    Triangle t;
    t.v[0] = Vec3(-0.0f, 0.0f, 1e-40f);
    t.v[1] = Vec3(0.0f, -0.0f, 1.0f);
    t.v[2] = Vec3(1.0f, 1.0f, -3.0e38f);
    const TriangleSoup s = {t, t};
    const std::string path = tmp_dir() + "/signed_zero.glb";
    scene::write_glb(path, s);
    EXPECT_TRUE(bitwise_equal(scene::load_gltf(path).triangles, s));
}

TEST(WriteGlb, FailureLeavesNoTempFileAndOldFileIntact) {
    const TriangleSoup s = scene::single(1, 0);
    EXPECT_THROW(scene::write_glb(tmp_dir() + "/no/such/dir/x.glb", s), std::runtime_error);
    EXPECT_FALSE(fs::exists(tmp_dir() + "/no"));

    // A directory where the file should go: rename fails, the temp is removed.
    const std::string blocked = tmp_dir() + "/blocked.glb";
    fs::create_directories(blocked + "/inside");
    EXPECT_THROW(scene::write_glb(blocked, s), std::runtime_error);
    EXPECT_TRUE(leftover_temporaries(tmp_dir()).empty());
    EXPECT_TRUE(fs::is_directory(blocked + "/inside"));

    const std::string path = tmp_dir() + "/replaced.glb";
    scene::write_glb(path, scene::copies(1, 10));
    scene::write_glb(path, s);
    EXPECT_EQ(scene::load_gltf(path).triangles.size(), 1u);

    EXPECT_THROW(scene::write_glb(path, {}), std::invalid_argument);
    Triangle nan = s[0];
    nan.v[1].y = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(scene::write_glb(path, {nan}), std::invalid_argument);
    EXPECT_EQ(scene::load_gltf(path).triangles.size(), 1u);
}

}  // namespace
