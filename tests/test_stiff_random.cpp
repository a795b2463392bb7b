// Random stiff scenes (tests/stiff_soup.h), each built by the paper's builder and checked by
// the independent verifier; the builders beyond the paper meet the same scenes in
// tests/future/test_future_builders.cpp.
#include "core/build.h"
#include "core/verify.h"
#include "stiff_soup.h"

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
using namespace sbvh::stiff;

namespace {

bool same_tree(const Tree& a, const Tree& b) {
    // memcmp of no bytes still wants non-null pointers, which an empty vector need not have.
    return a.nodes.size() == b.nodes.size() && a.references == b.references &&
           (a.nodes.empty() || std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(Node)) == 0);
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
}

// Under the sanitizers (build/asan, ten times slower) a fifth of the seeds: the fuzz target
// fuzz/fuzz_builder.cpp searches these soups there far more widely.
#ifdef SBVH_SANITIZED
constexpr uint32_t kSeeds = 400, kSeedsAnyParameters = 100;
#else
constexpr uint32_t kSeeds = 2000, kSeedsAnyParameters = 500;
#endif

}  // namespace

// 2000 seeds (about 30 s) and two found among 20,000 (1 .. 20000 pass): slivers that the float
// triangle test "hit" off themselves (core/verify.cpp, on_its_triangle).
TEST(RandomStiffScenes, BuildValidTrees) {
    for (uint32_t seed = 1; seed <= kSeeds; ++seed) check_seed(seed, false);
    for (uint32_t seed : {10956u, 11296u}) check_seed(seed, false);
}

// With the builder's parameters drawn too (20,000 seeds of them pass; 500 here).
TEST(RandomStiffScenes, BuildValidTreesWithAnyParameters) {
    for (uint32_t seed = 1; seed <= kSeedsAnyParameters; ++seed) check_seed(seed, true);
}
