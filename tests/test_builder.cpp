// The builder on hand-computed cases, its clipping, determinism, memory bounds and the
// stiff inputs of scene/generators.h, each checked by the independent verifier.
#include "core/verify.h"
#include "core/build.h"
#include "sbvh/object_split.h"
#include "sbvh/reference.h"
#include "sbvh/spatial_split.h"
#include "scene/generators.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

using namespace sbvh;

namespace {

Triangle tri(Vec3 a, Vec3 b, Vec3 c) { return Triangle{{a, b, c}}; }

// A unit right triangle in the z = 0 plane translated by `o`.
Triangle unit_tri(Vec3 o) { return tri(o, o + Vec3(1, 0, 0), o + Vec3(0, 1, 0)); }

bool same_tree(const Tree& a, const Tree& b) {
    return a.nodes.size() == b.nodes.size() && a.references == b.references &&
           std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(Node)) == 0;
}

void expect_valid(const TriangleSoup& soup, const Tree& tree, const char* what) {
    sbvh::VerifyOptions options;
    options.rays = 500;
    const sbvh::VerifyReport report = sbvh::verify_tree(soup, tree, options);
    EXPECT_TRUE(report.ok) << what << ": " << sbvh::format_summary(report);
}

}  // namespace

TEST(Bounds, AreaIsFiniteForHugeAndNonZeroForTinyBoxes) {
    Bounds huge{Vec3(-3e38f), Vec3(3e38f)};
    EXPECT_TRUE(std::isfinite(huge.area()));
    EXPECT_GT(huge.area(), 1e77);
    Bounds tiny{Vec3(1e-30f), Vec3(2e-30f)};
    EXPECT_GT(tiny.area(), 0.0);
    EXPECT_EQ(Bounds::empty().area(), 0.0);
}

TEST(SplitReference, RightTriangleAtHalf) {
    const Triangle t = tri(Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0));
    Bounds left, right;
    split_reference(t, t.bounds(), 0, 1.0f, left, right);
    // Left part is the quad (0,0)-(1,0)-(1,1)-(0,2); right part the triangle (1,0)-(2,0)-(1,1).
    EXPECT_FLOAT_EQ(left.lo.x, 0); EXPECT_FLOAT_EQ(left.hi.x, 1);
    EXPECT_FLOAT_EQ(left.lo.y, 0); EXPECT_FLOAT_EQ(left.hi.y, 2);
    EXPECT_FLOAT_EQ(right.lo.x, 1); EXPECT_FLOAT_EQ(right.hi.x, 2);
    EXPECT_FLOAT_EQ(right.lo.y, 0); EXPECT_NEAR(right.hi.y, 1, 1e-6);
    EXPECT_GE(right.hi.y, 1.0f);  // conservative, never inward
}

TEST(SplitReference, PlaneMissingTheTriangleLeavesOneSideEmpty) {
    const Triangle t = unit_tri(Vec3(0));
    Bounds left, right;
    split_reference(t, t.bounds(), 0, 5.0f, left, right);
    EXPECT_FALSE(left.is_empty());
    EXPECT_TRUE(right.is_empty());
}

// Random triangles and planes: every sampled point of the triangle lies in the box of its
// side, and the boxes never leave the reference's box; chop_reference agrees per slab.
TEST(SplitReference, ConservativeOnRandomTriangles) {
    std::mt19937 rng(7);
    auto u = [&] { return float(rng() % 2000001) / 1000000.0f - 1.0f; };
    for (int trial = 0; trial < 2000; ++trial) {
        const float scale = std::pow(10.0f, float(int(rng() % 13) - 6));
        const Triangle t = tri(Vec3(u(), u(), u()) * scale, Vec3(u(), u(), u()) * scale,
                               Vec3(u(), u(), u()) * scale);
        const int axis = int(rng() % 3);
        const Bounds box = t.bounds();
        float planes[9];
        for (int i = 0; i <= 8; ++i) planes[i] = bin_plane(box.lo[axis], box.hi[axis], 8, i);
        const float plane = planes[1 + rng() % 7];
        Bounds left, right, slab[8];
        split_reference(t, box, axis, plane, left, right);
        chop_reference(t, box, axis, planes, 0, 7, slab);
        EXPECT_TRUE(box.contains(left) && box.contains(right));
        for (int s = 0; s < 50; ++s) {
            double a = (rng() % 1001) / 1000.0, b = (rng() % 1001) / 1000.0;
            if (a + b > 1) a = 1 - a, b = 1 - b;
            double p[3];
            for (int k = 0; k < 3; ++k)
                p[k] = double(t.v[0][k]) + a * (double(t.v[1][k]) - t.v[0][k]) + b * (double(t.v[2][k]) - t.v[0][k]);
            auto inside = [&](const Bounds& bx) {
                for (int k = 0; k < 3; ++k)
                    if (!(p[k] >= bx.lo[k] && p[k] <= bx.hi[k])) return false;
                return true;
            };
            if (p[axis] <= plane) { EXPECT_TRUE(inside(left)) << "trial " << trial; }
            if (p[axis] >= plane) { EXPECT_TRUE(inside(right)) << "trial " << trial; }
            bool in_some_slab = false;
            for (int i = 0; i < 8; ++i)
                if (p[axis] >= planes[i] && p[axis] <= planes[i + 1]) in_some_slab |= inside(slab[i]);
            EXPECT_TRUE(in_some_slab) << "trial " << trial;
        }
    }
}

// Two clusters of two triangles: the root must split between the clusters, each cluster
// becomes a leaf (leaf cost 2*A < 1*A + 2*(A/2)... computed below), and the SAH matches
// the formula evaluated by hand.
// find_object_split sorts a node's references by centroid with a comparison sort below 48
// references, a radix sort of 8-bit digits from 48 and one of 11-bit digits from 512 up. All
// must give the same order as an independent stable sort by centroid (ties in index order, -0
// before +0), so that the tree never depends on which side of a switch a node falls. The centroids mix many exact ties, both zeros,
// negatives, subnormals and values near FLT_MAX, i.e. every part of the radix key.
TEST(ObjectSplit, ComparisonAndRadixSortAgreeAroundTheSwitch) {
    std::mt19937 rng(7);
    const float pool[] = {-0.0f, 0.0f, 1.0f, -1.0f, 1e-40f, -1e-40f, 3e38f, -3e38f, 0.5f, 2.0f, 1024.0f};
    std::vector<uint32_t> sizes;
    for (uint32_t n = 40; n <= 56; ++n) sizes.push_back(n);
    for (uint32_t n = 500; n <= 530; ++n) sizes.push_back(n);
    for (uint32_t n : sizes) {
        for (int axis = 0; axis < 3; ++axis) {
            std::vector<Reference> refs(n);
            std::vector<float> centroid(n);
            for (uint32_t i = 0; i < n; ++i) {
                // Boxes of zero extent: the centroid is exactly the coordinate.
                const float c = rng() % 3 == 0 ? pool[rng() % std::size(pool)]
                                               : float(int(rng() % 64) - 32) * 0.25f;
                Vec3 p(float(rng() % 7), float(rng() % 5), float(rng() % 3));
                p[axis] = c;
                refs[i].box = Bounds{p, p};
                refs[i].triangle = i;
                centroid[i] = c;
            }
            std::vector<uint32_t> expected(n);
            std::iota(expected.begin(), expected.end(), 0u);
            std::stable_sort(expected.begin(), expected.end(), [&](uint32_t a, uint32_t b) {
                const float x = centroid[a], y = centroid[b];
                return x < y || (x == y && std::signbit(x) && !std::signbit(y));
            });
            std::vector<SortKey> keys(n), tmp(n);
            std::vector<Bounds> sorted(n);
            const ObjectSplit split = find_object_split(refs.data(), n, axis, keys.data(), tmp.data(), sorted.data());
            ASSERT_TRUE(split.valid()) << n;
            std::vector<uint32_t> got(n);
            for (uint32_t i = 0; i < n; ++i) got[i] = split.order[i].index;
            ASSERT_EQ(got, expected) << "n = " << n << ", axis " << axis
                                     << (n < 48 ? " (comparison sort)" : n < 512 ? " (8-bit radix sort)" : " (radix sort)");
        }
    }
}

TEST(Builder, HandComputedTwoClusters) {
    TriangleSoup soup = {unit_tri(Vec3(0, 0, 0)), unit_tri(Vec3(0, 0, 0)),
                         unit_tri(Vec3(10, 0, 0)), unit_tri(Vec3(10, 0, 0))};
    BuildParams params;
    params.max_leaf = 8;
    BuildStats stats;
    const Tree tree = build(soup, params, &stats);
    measure_tree(tree, params, stats);
    ASSERT_EQ(tree.nodes.size(), 3u);
    const Node& root = tree.nodes[0];
    ASSERT_FALSE(root.is_leaf());
    const Node& l = tree.nodes[root.a];
    const Node& r = tree.nodes[root.b];
    ASSERT_TRUE(l.is_leaf() && r.is_leaf());
    EXPECT_EQ(l.count, 2u);
    EXPECT_EQ(r.count, 2u);
    EXPECT_FLOAT_EQ(l.box.hi.x, 1.0f);
    EXPECT_FLOAT_EQ(r.box.lo.x, 10.0f);
    // Root box 11 x 1 x 0: area 22. Each leaf 1 x 1 x 0: area 2.
    // SAH = (1 * 22 + 2 * 2 + 2 * 2) / 22.
    EXPECT_DOUBLE_EQ(stats.sah, (22.0 + 4.0 + 4.0) / 22.0);
    EXPECT_EQ(stats.object_splits, 1u);
    EXPECT_EQ(stats.spatial_splits, 0u);
    expect_valid(soup, tree, "two clusters");
}

// Leaf decision: with a very high traversal cost splitting never pays, so up to max_leaf
// references stay in one leaf; above max_leaf the node must split anyway.
TEST(Builder, LeafCostAgainstSplitCost) {
    TriangleSoup soup;
    for (int i = 0; i < 6; ++i) soup.push_back(unit_tri(Vec3(float(i) * 3, 0, 0)));
    BuildParams params;
    params.traversal_cost = 1000;
    params.max_leaf = 8;
    EXPECT_EQ(build(soup, params).nodes.size(), 1u);
    params.max_leaf = 4;
    EXPECT_GT(build(soup, params).nodes.size(), 1u);
    params.traversal_cost = 1;
    params.max_leaf = 8;
    // Cheap traversal: six separated triangles end in single-triangle leaves.
    const Tree tree = build(soup, params);
    EXPECT_EQ(tree.nodes.size(), 11u);
    expect_valid(soup, tree, "six triangles");
}

// A long sliver crossing a row of small triangles: the object split cannot separate it, a
// spatial split can, and the SAH is better with spatial splits than without.
TEST(Builder, SpatialSplitUsedWhereItPays) {
    TriangleSoup soup;
    for (int i = 0; i < 64; ++i) {
        const float x = float(i);
        soup.push_back(tri(Vec3(x, 0, 0), Vec3(x + 0.5f, 0, 0), Vec3(x, 0.5f, 0)));
        soup.push_back(tri(Vec3(x, 0, 1), Vec3(x + 0.5f, 0, 1), Vec3(x, 0.5f, 1)));
    }
    soup.push_back(tri(Vec3(0, 0, 0.5f), Vec3(64, 0.5f, 0.5f), Vec3(64, 0.6f, 0.5f)));
    soup.push_back(tri(Vec3(0, 0.5f, 0), Vec3(64, 0, 1), Vec3(64, 0.1f, 1)));
    BuildParams params;
    BuildStats with, without;
    const Tree tree = build(soup, params, &with);
    measure_tree(tree, params, with);
    params.alpha = INFINITY;
    measure_tree(build(soup, params, &without), params, without);
    EXPECT_GT(with.spatial_splits, 0u);
    EXPECT_EQ(without.spatial_splits, 0u);
    EXPECT_GT(with.references, soup.size());
    EXPECT_LT(with.sah, without.sah);
    expect_valid(soup, tree, "sliver");
}

TEST(Builder, DeterministicBitwise) {
    const TriangleSoup soup = scene::generate("interior", 3, 5000);
    BuildParams params;
    const Tree a = build(soup, params);
    const Tree b = build(soup, params);
    EXPECT_TRUE(same_tree(a, b));
}

// Without slack no duplicate fits: every node that wanted a spatial split falls back, the
// pool never overflows, and the tree is still valid.
TEST(Builder, ZeroSlackNeverOverflows) {
    const TriangleSoup soup = scene::generate("spanning", 1, 0);
    BuildParams params;
    params.slack = 0;
    BuildStats stats;
    const Tree tree = build(soup, params, &stats);
    EXPECT_EQ(stats.references, soup.size());
    EXPECT_EQ(stats.slack_used, 0u);
    EXPECT_EQ(stats.spatial_splits, 0u);
    EXPECT_GT(stats.slack_fallbacks, 0u);
    expect_valid(soup, tree, "zero slack");
}

// A node whose spatial split finds no room for its duplicates is judged again with the object
// split alone. Six copies of a flat triangle: clipping them would pay (the two halves' boxes
// hold less area than the whole), splitting them whole cannot (both sides get the same box),
// so without room they are one leaf, not an object split of 3 + 3.
TEST(Builder, NoRoomForASpatialSplitJudgesTheLeafAgainstTheObjectSplit) {
    const TriangleSoup soup(6, unit_tri(Vec3(0)));
    BuildParams params;
    params.slack = 0;
    BuildStats stats;
    const Tree tree = build(soup, params, &stats);
    ASSERT_EQ(tree.nodes.size(), 1u);
    EXPECT_EQ(tree.nodes[0].count, 6u);
    EXPECT_EQ(stats.slack_fallbacks, 0u);
    expect_valid(soup, tree, "six copies, no slack");
    // With room the spatial split is taken, so it is the cheaper choice the leaf lost to.
    params.slack = 2;
    const Tree roomy = build(soup, params, &stats);
    EXPECT_GT(roomy.nodes.size(), 1u);
    EXPECT_GT(stats.spatial_splits, 0u);
}

TEST(Builder, SlackBoundsReferenceGrowth) {
    for (double slack : {0.05, 0.5, 2.0}) {
        const TriangleSoup soup = scene::generate("spanning", 2, 0);
        BuildParams params;
        params.slack = slack;
        BuildStats stats;
        build(soup, params, &stats);
        EXPECT_LE(stats.references, stats.reference_capacity) << slack;
        EXPECT_LE(double(stats.references), double(soup.size()) * (1 + slack) + 1) << slack;
    }
}

TEST(Builder, NonFiniteTrianglesAreLeftOut) {
    TriangleSoup soup = {unit_tri(Vec3(0)), unit_tri(Vec3(5)),
                         tri(Vec3(NAN, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)),
                         tri(Vec3(INFINITY, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0))};
    BuildStats stats;
    const Tree tree = build(soup, BuildParams{}, &stats);
    measure_tree(tree, BuildParams{}, stats);
    EXPECT_EQ(stats.skipped_triangles, 2u);
    EXPECT_EQ(stats.references, 2u);
    EXPECT_TRUE(std::isfinite(stats.sah));
    expect_valid(soup, tree, "non-finite");
}

TEST(Builder, EmptyInputGivesEmptyTree) {
    BuildStats stats;
    const Tree tree = build({}, BuildParams{}, &stats);
    measure_tree(tree, BuildParams{}, stats);
    EXPECT_TRUE(tree.nodes.empty());
    EXPECT_EQ(stats.sah, 0.0);
}

// Every stiff generator: a valid tree, finite report, bounded references and depth.
class StiffScene : public ::testing::TestWithParam<std::string> {};

TEST_P(StiffScene, BuildsAValidTree) {
    const TriangleSoup soup = scene::generate(GetParam(), 1, 0);
    ASSERT_FALSE(soup.empty());
    BuildParams params;
    BuildStats stats;
    const Tree tree = build(soup, params, &stats);
    measure_tree(tree, params, stats);
    EXPECT_TRUE(std::isfinite(stats.sah)) << stats.sah;
    EXPECT_GE(stats.sah, 0.0);
    EXPECT_LE(stats.references, stats.reference_capacity);
    EXPECT_LE(stats.shape.depth, params.max_depth + 1);
    EXPECT_EQ(stats.skipped_triangles, 0u);
    expect_valid(soup, tree, GetParam().c_str());
    // Deterministic here too.
    EXPECT_TRUE(same_tree(tree, build(soup, params)));
}

INSTANTIATE_TEST_SUITE_P(Generators, StiffScene,
                         ::testing::Values("copies", "degenerate", "coplanar", "huge", "tiny", "far",
                                           "far_collapsed", "mixed_scales", "spanning", "single"));

// Piles of identical references still halve: depth stays logarithmic, leaves small.
TEST(Builder, IdenticalCopiesSplitByCount) {
    TriangleSoup soup(1000, unit_tri(Vec3(1, 2, 3)));
    BuildStats stats;
    const Tree tree = build(soup, BuildParams{}, &stats);
    measure_tree(tree, BuildParams{}, stats);
    EXPECT_LE(stats.shape.depth, 12u);
    EXPECT_LE(stats.shape.largest_leaf, 8u);
    EXPECT_EQ(stats.references, soup.size());
    expect_valid(soup, tree, "copies");
}
