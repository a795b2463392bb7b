// The Embree driver's pieces (tools/embree), built only where Embree is installed: its trees
// pass our verifier with non-finite triangles left out and counted, spatial splits happen, the
// device keeps to its thread count, and Embree's AO on the renderer's rays matches the CPU
// reference. The command itself is tested by tests/test_embree.py.
#include "core/build.h"
#include "core/verify.h"
#include "render/ao_types.h"
#include "render/camera.h"
#include "render/cpu_reference.h"
#include "render/framing.h"
#include "render/gpu_bvh.h"
#include "scene/generators.h"
#include "tools/embree/ao.h"
#include "tools/embree/bvh.h"
#include "tools/embree/device.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using embree_tool::BuildTimes;
using embree_tool::BvhBuilder;
using embree_tool::Device;

// One device for the whole suite, of 1 thread: Embree's TBB thread limit is process-wide, and
// TBB left to itself would start a worker per further CPU.
const Device& device() {
    static const Device d(1);
    return d;
}

sbvh::Tree build(const sbvh::TriangleSoup& soup, uint64_t* skipped = nullptr, sbvh::BuildParams params = {}) {
    BvhBuilder builder(device(), soup, params);
    BuildTimes t;
    sbvh::Tree tree = builder.build(t);
    if (skipped) *skipped = builder.skipped();
    EXPECT_GE(t.build_ms, t.prims_ms);
    return tree;
}

TEST(EmbreeBvh, InteriorPassesTheVerifierWithSpatialSplits) {
    const sbvh::TriangleSoup soup = scene::interior(1, 6000);
    const sbvh::Tree tree = build(soup);
    const sbvh::VerifyReport r = sbvh::verify_tree(soup, tree);
    EXPECT_TRUE(r.ok) << sbvh::format_summary(r);
    EXPECT_GT(tree.references.size(), soup.size()) << "no spatial split: Embree fell back to binned SAH";
    EXPECT_LE(sbvh::tree_shape(tree).largest_leaf, 8u);
    // Same quality class as ours (our builder: the paper's; a factor 1.2 either way is generous).
    sbvh::BuildStats ours;
    sbvh::measure_tree(sbvh::build(soup, sbvh::BuildParams{}, &ours), sbvh::BuildParams{}, ours);
    EXPECT_LT(sbvh::sah_cost(tree), 1.2 * ours.sah);
    EXPECT_GT(sbvh::sah_cost(tree), ours.sah / 1.2);
}

TEST(EmbreeBvh, NonFiniteTrianglesAreLeftOutAndCounted) {
    sbvh::TriangleSoup soup = scene::hairball(2, 1000);
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    soup[3].v[1].x = nan;
    soup[10].v[2].z = inf;
    soup.push_back({{sbvh::Vec3(-inf), sbvh::Vec3(0.0f), sbvh::Vec3(1.0f)}});
    uint64_t skipped = 0;
    const sbvh::Tree tree = build(soup, &skipped);
    EXPECT_EQ(skipped, 3u);
    for (uint32_t id : tree.references) EXPECT_TRUE(soup[id].is_finite()) << "triangle " << id;
    const sbvh::VerifyReport r = sbvh::verify_tree(soup, tree);
    EXPECT_TRUE(r.ok) << sbvh::format_summary(r);
    EXPECT_EQ(r.skipped_triangles, 3u);
}

TEST(EmbreeBvh, EmptyAndSingleTriangle) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    uint64_t skipped = 0;
    const sbvh::Tree none = build({{{sbvh::Vec3(nan), sbvh::Vec3(0.0f), sbvh::Vec3(1.0f)}}}, &skipped);
    EXPECT_TRUE(none.nodes.empty());
    EXPECT_EQ(skipped, 1u);

    const sbvh::TriangleSoup one = scene::single(1, 1);
    const sbvh::Tree tree = build(one);
    ASSERT_EQ(tree.nodes.size(), 1u);
    EXPECT_EQ(tree.nodes[0].count, 1u);
    EXPECT_TRUE(sbvh::verify_tree(one, tree).ok);
}

TEST(EmbreeBvh, WithoutSlackNoTriangleIsSplit) {
    sbvh::BuildParams p;
    p.slack = 0.0;  // no spare room: Embree builds without spatial splits
    const sbvh::TriangleSoup soup = scene::spanning(1, 1000);
    const sbvh::Tree tree = build(soup, nullptr, p);
    EXPECT_EQ(tree.references.size(), soup.size());
    EXPECT_TRUE(sbvh::verify_tree(soup, tree).ok);
}

TEST(EmbreeDevice, KeepsToItsThreads) {
    // "threads=1": no TBB worker, however many CPUs the machine has (a test on one CPU
    // cannot tell, tests/test_embree.py checks 2 threads on the command).
    const int before = embree_tool::process_threads();
    ASSERT_GT(before, 0);
    build(scene::interior(3, 20000));
    EXPECT_EQ(embree_tool::process_threads() - before, 0);
    EXPECT_EQ(device().describe()["threads"], 1);
}

TEST(EmbreeAo, MatchesTheCpuReferenceOnTheSameRays) {
    const sbvh::TriangleSoup soup = scene::interior(1, 6000);
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(soup));
    rt::AoParams p = rt::framed_ao_params(f, 48, 32, 8, 0.0, "interior");
    const rt::CameraRays rays = rt::camera_rays(rt::framed_camera(f, 48.0f / 32.0f, "interior"), p.width, p.height);
    const rt::GpuBvh bvh = rt::make_gpu_bvh(sbvh::build(soup, sbvh::BuildParams{}), soup, f.scale_exp);
    const rt::AoImage ref = rt::render_cpu(bvh, rays, p, 2);
    const embree_tool::AoScene scene(device(), soup, f.scale_exp);
    const rt::AoImage img = scene.render(rays, p, 2);
    ASSERT_EQ(img.pixels.size(), ref.pixels.size());
    EXPECT_EQ(img.primary_hits, ref.primary_hits);
    EXPECT_EQ(img.rays, ref.rays);
    // The same rays from the same hits: pixels differ only where the two intersection tests
    // round differently (grazing AO rays, hits on shared edges).
    int differ = 0;
    double sum_a = 0, sum_b = 0;
    for (size_t i = 0; i < img.pixels.size(); ++i) {
        differ += img.pixels[i] != ref.pixels[i];
        sum_a += img.pixels[i];
        sum_b += ref.pixels[i];
    }
    EXPECT_LE(differ, int(img.pixels.size()) / 20);
    EXPECT_NEAR(sum_a / img.pixels.size(), sum_b / ref.pixels.size(), 0.005);
}

}  // namespace
