// Random stiff scenes: seeded soups that mix the stiff cases of scene/generators.h within one
// scene (scales from denormal to 1e37, offsets up to 1e37, degenerate, coplanar, duplicated,
// spanning and non-finite triangles), each built and checked by the independent verifier.
// The generators give one stiff case a scene; bugs hide where they meet.
#include "core/build.h"
#include "core/verify.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

using namespace sbvh;

namespace {

struct StiffSoup {
    TriangleSoup soup;
    std::string recipe;  // what the seed drew, for the failure message
};

StiffSoup random_stiff_soup(uint32_t seed) {
    std::mt19937 rng(seed);
    auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    auto chance = [&](double p) { return uniform(0, 1) < p; };
    StiffSoup out;
    const double scale = std::pow(10.0, uniform(-40, 37));  // below FLT_MIN (denormals) up to 1e37
    const double offset = chance(0.5) ? std::pow(10.0, uniform(0, 37)) * (chance(0.5) ? 1 : -1) : 0.0;
    const int n = 1 + int(uniform(0, 600));
    char recipe[160];
    std::snprintf(recipe, sizeof recipe, "seed %u: %d triangles, scale %.3g, offset %.3g", seed, n, scale, offset);
    out.recipe = recipe;
    auto point = [&]() {
        Vec3 p;
        for (int k = 0; k < 3; ++k) p[k] = float(offset + scale * uniform(-1, 1));
        return p;
    };
    const float plane = float(offset + scale * uniform(-1, 1));
    for (int i = 0; i < n; ++i) {
        Triangle t{{point(), point(), point()}};
        const double kind = uniform(0, 1);
        if (kind < 0.10 && !out.soup.empty()) {
            t = out.soup[size_t(uniform(0, double(out.soup.size())))];  // a duplicate
        } else if (kind < 0.18) {
            t.v[1] = t.v[0];  // an edge collapsed
        } else if (kind < 0.22) {
            t.v[1] = t.v[2] = t.v[0];  // a point
        } else if (kind < 0.30) {
            const double s = uniform(0, 1);  // collinear
            for (int k = 0; k < 3; ++k) t.v[2][k] = float(double(t.v[0][k]) + (double(t.v[1][k]) - t.v[0][k]) * s);
        } else if (kind < 0.45) {
            for (Vec3& v : t.v) v.z = plane;  // coplanar with others
        } else if (kind < 0.50) {
            for (int k = 0; k < 3; ++k) {  // spanning the scene
                t.v[0][k] = float(offset - scale);
                t.v[1][k] = float(offset + scale);
            }
        } else if (kind < 0.55) {
            const double tiny = scale * std::pow(10.0, uniform(-12, -3));  // a sliver
            for (int k = 0; k < 3; ++k) {
                t.v[1][k] = float(double(t.v[0][k]) + tiny * uniform(-1, 1));
                t.v[2][k] = float(double(t.v[0][k]) + tiny * uniform(-1, 1));
            }
        } else if (kind < 0.57) {
            const float bad[] = {NAN, INFINITY, -INFINITY};
            t.v[int(uniform(0, 3))][int(uniform(0, 3))] = bad[int(uniform(0, 3))];
        }
        out.soup.push_back(t);
    }
    return out;
}

size_t non_finite(const TriangleSoup& soup) {
    size_t bad = 0;
    for (const Triangle& t : soup) {
        bool finite = true;
        for (const Vec3& v : t.v)
            for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(v[k]);
        bad += !finite;
    }
    return bad;
}

bool same_tree(const Tree& a, const Tree& b) {
    return a.nodes.size() == b.nodes.size() && a.references == b.references &&
           std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(Node)) == 0;
}

// Builder parameters drawn from the seed: bins, slack (none included), leaf sizes, alpha
// (spatial splits never, as Stich et al., or everywhere), depth limits and the cost ratio.
BuildParams random_params(uint32_t seed, std::string& drawn) {
    std::mt19937 rng(seed * 7919u);
    auto pick = [&](int n) { return size_t(std::uniform_int_distribution<int>(0, n - 1)(rng)); };
    BuildParams p;
    p.spatial_bins = 2 + int(pick(255));
    p.slack = std::array<double, 4>{0.0, 0.01, 0.5, 2.0}[pick(4)];
    p.max_leaf = std::array<uint32_t, 4>{1, 2, 8, 32}[pick(4)];
    p.min_leaf = std::min(p.max_leaf, std::array<uint32_t, 3>{1, 2, 4}[pick(3)]);
    p.alpha = std::array<double, 3>{0.0, 1e-5, 1.0}[pick(3)];
    p.max_depth = std::array<uint32_t, 3>{64, 8, 1}[pick(3)];
    p.traversal_cost = std::array<double, 3>{1.0, 0.01, 100.0}[pick(3)];
    char text[200];
    std::snprintf(text, sizeof text, "bins %d, slack %g, leaves %u..%u, alpha %g, max depth %u, Ct %g", p.spatial_bins,
                  p.slack, p.min_leaf, p.max_leaf, p.alpha, p.max_depth, p.traversal_cost);
    drawn = text;
    return p;
}

// Each seed's scene, built and checked; a failure names its seed and what it drew.
void check_seed(uint32_t seed, bool any_params) {
    const StiffSoup s = random_stiff_soup(seed);
    SCOPED_TRACE(s.recipe);
    std::string drawn = "default parameters";
    BuildParams params = any_params ? random_params(seed, drawn) : BuildParams{};
    if (!any_params) params.spatial_bins = 8 + int(seed % 4) * 8;
    SCOPED_TRACE(drawn);
    BuildStats stats;
    const Tree tree = build(s.soup, params, &stats);
    measure_tree(tree, params, stats);
    EXPECT_EQ(stats.skipped_triangles, non_finite(s.soup));
    EXPECT_TRUE(std::isfinite(stats.sah)) << "SAH " << stats.sah;
    EXPECT_LE(stats.references, stats.reference_capacity);
    EXPECT_LE(stats.shape.depth, params.max_depth + 1);
    VerifyOptions options;
    options.rays = 300;
    options.seed = seed;
    const VerifyReport report = verify_tree(s.soup, tree, options);
    EXPECT_TRUE(report.ok) << format_summary(report);
    EXPECT_TRUE(same_tree(tree, build(s.soup, params))) << "not deterministic";
    // The future series' parameters build the same tree here too: searches in chunks (with
    // their boxes joined across chunk edges, where the sign of a zero can differ), the spatial
    // searches run first, and the serial bottom.
    BuildParams chunked = params;
    chunked.threads = 3;
    chunked.parallel_top = 16;
    chunked.spatial_first = true;
    chunked.serial_bottom = 64;
    EXPECT_TRUE(same_tree(tree, build(s.soup, chunked))) << "another tree in chunks";
}

}  // namespace

// 2000 seeds (about 30 s) and two found among 20,000 (1 .. 20000 pass): slivers that the float
// triangle test "hit" off themselves (core/verify.cpp, on_its_triangle).
TEST(RandomStiffScenes, BuildValidTrees) {
    for (uint32_t seed = 1; seed <= 2000; ++seed) check_seed(seed, false);
    for (uint32_t seed : {10956u, 11296u}) check_seed(seed, false);
}

// With the builder's parameters drawn too (20,000 seeds of them pass; 500 here).
TEST(RandomStiffScenes, BuildValidTreesWithAnyParameters) {
    for (uint32_t seed = 1; seed <= 500; ++seed) check_seed(seed, true);
}
