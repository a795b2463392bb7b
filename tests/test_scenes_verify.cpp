// The serial builder over every generated scene and every real scene in ../shared/scenes,
// each tree checked by the independent verifier (what `sbvh verify SCENE` does).
#include "core/verify.h"
#include "core/build.h"
#include "scene/generators.h"
#include "scene/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

namespace {

void build_and_verify(const sbvh::TriangleSoup& soup, const std::string& what) {
    sbvh::BuildStats stats;
    const sbvh::Tree tree = sbvh::build(soup, sbvh::BuildParams{}, &stats);
    sbvh::measure_tree(tree, sbvh::BuildParams{}, stats);
    EXPECT_TRUE(std::isfinite(stats.sah)) << what;
    EXPECT_LE(stats.references, stats.reference_capacity) << what;
    const sbvh::VerifyReport report = sbvh::verify_tree(soup, tree, sbvh::VerifyOptions{});
    EXPECT_TRUE(report.ok) << what << ": " << sbvh::format_summary(report);
    EXPECT_GT(report.rays_checked, 0u) << what;
    EXPECT_GT(report.points_checked, soup.size()) << what;
}

}  // namespace

class GeneratedScene : public ::testing::TestWithParam<std::pair<const char*, uint64_t>> {};

TEST_P(GeneratedScene, BuildsAndVerifies) {
    const auto [kind, triangles] = GetParam();
    build_and_verify(scene::generate(kind, 1, triangles), kind);
}

INSTANTIATE_TEST_SUITE_P(Generators, GeneratedScene,
                         ::testing::Values(std::make_pair("hairball", 10000), std::make_pair("interior", 10000),
                                           std::make_pair("hairball", 200000), std::make_pair("interior", 100000)));

class SharedScene : public ::testing::TestWithParam<const char*> {};

TEST_P(SharedScene, BuildsAndVerifies) {
    const std::filesystem::path path = std::filesystem::path(SBVH_SHARED_SCENES) / GetParam();
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " absent: real scenes not available here";
    const scene::Scene s = scene::load_gltf(path.string());
    build_and_verify(s.triangles, GetParam());
}

INSTANTIATE_TEST_SUITE_P(Real, SharedScene,
                         ::testing::Values("bunny.glb", "armadillo.glb", "engine.glb",
                                           "flight-helmet/FlightHelmet.gltf", "dragon.glb"));
