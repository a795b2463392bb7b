// A builder beyond the paper, whichever this executable links (one executable per future
// variant, see tests/CMakeLists.txt): its tunables and thread counts change how the tree is
// built, never the tree. Every tunable at the edges of its range, its default, its word and
// a few values between, at 1 and 2 threads, builds the tree of its defaults at 1 thread
// (the same structure, references and split counts; tests/test_future.py and
// scripts/check_variants.py tie that tree to NoOpenMP's), on every generated kind and on
// random stiff scenes with random parameters. A builder built twice on the same threads must
// not carry anything over (node chunks keep a thread_local cursor).
#include "core/build.h"
#include "core/tree_hash.h"
#include "core/verify.h"
#include "scene/generators.h"
#include "stiff_soup.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

using namespace sbvh;

namespace {

// The values each tunable is tried at: its ends, its default (or word) and one between.
std::vector<int64_t> values(const Tunable& t) {
    std::vector<int64_t> v = {t.min_value, 1000, t.default_value, t.max_value};
    v.erase(std::remove_if(v.begin(), v.end(), [&](int64_t x) { return x < t.min_value || x > t.max_value; }),
            v.end());
    if (t.word) v.push_back(t.word_value);
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return v;
}

struct Built {
    Tree tree;
    BuildStats stats;
};

Built built(const TriangleSoup& soup, const BuildParams& p) {
    Built b;
    b.tree = build(soup, p, &b.stats);
    return b;
}

// The same tree up to node numbering, and the same build.
void expect_same_tree(const Built& want, const Built& got, const std::string& what) {
    EXPECT_EQ(tree_structure_hash(want.tree), tree_structure_hash(got.tree)) << what;
    EXPECT_EQ(want.tree.nodes.size(), got.tree.nodes.size()) << what;
    EXPECT_EQ(want.stats.references, got.stats.references) << what;
    EXPECT_EQ(want.stats.object_splits, got.stats.object_splits) << what;
    EXPECT_EQ(want.stats.spatial_splits, got.stats.spatial_splits) << what;
    EXPECT_EQ(want.stats.slack_fallbacks, got.stats.slack_fallbacks) << what;
}

void expect_valid(const TriangleSoup& soup, const Tree& tree, const std::string& what) {
    VerifyOptions options;
    options.rays = 200;
    const VerifyReport report = verify_tree(soup, tree, options);
    EXPECT_TRUE(report.ok) << what << ": " << format_summary(report);
}

// Every tunable swept alone, the others at their defaults, at each thread count; `few` tries
// only its default and 1000.
void check_tunables(const TriangleSoup& soup, const std::string& scene, std::vector<int> thread_counts,
                    bool few = false) {
    // The verified tree: every other build must be it, up to node numbering (the structure
    // hash covers every box and leaf).
    const Built reference = built(soup, BuildParams{});
    expect_valid(soup, reference.tree, scene);
    for (int threads : thread_counts) {
        for (const Tunable& t : builder_tunables()) {
            for (int64_t value : few ? std::vector<int64_t>{t.default_value, 1000} : values(t)) {
                BuildParams p;
                p.threads = threads;
                p.tunables[t.name] = value;
                const std::string what = scene + ", " + std::to_string(threads) + " threads, --" + t.name + " " +
                                         std::to_string(value);
                expect_same_tree(reference, built(soup, p), what);
                // Again on the same threads: nothing may carry over from one build to the next.
                if (value == t.default_value) expect_same_tree(reference, built(soup, p), what + ", built again");
            }
        }
        BuildParams p;
        p.threads = threads;
        expect_same_tree(reference, built(soup, p), scene + ", " + std::to_string(threads) + " threads");
    }
}

}  // namespace

TEST(FutureBuilder, TunablesAndThreadsKeepTheTreeOnEveryKind) {
    for (const std::string& kind : scene::generator_kinds()) {
        SCOPED_TRACE(kind);
        check_tunables(scene::generate(kind, 7, std::min<uint64_t>(scene::default_triangles(kind), 2000)), kind,
                       {1, 2});
    }
    // Large enough for up to four chunks of 8192 references a search and for several node
    // chunks per thread. (More threads than the machine's two cores would spin in the
    // runtime's waits far longer than they build; tests/future/test_chunked_search.cpp tries
    // every chunk count.)
    check_tunables(scene::generate("interior", 3, 40000), "interior 40k", {2}, true);
}

// Random stiff scenes and parameters (tests/stiff_soup.h), every tunable drawn at once.
TEST(FutureBuilder, RandomStiffScenesKeepTheTreeWithAnyTunables) {
    for (uint32_t seed = 1; seed <= 300; ++seed) {
        const stiff::StiffSoup s = stiff::random_stiff_soup(seed);
        std::string drawn;
        BuildParams p = stiff::random_params(seed, drawn);
        SCOPED_TRACE(s.recipe + "; " + drawn);
        const Built reference = built(s.soup, p);
        p.threads = 1 + int(seed % 2);
        for (const Tunable& t : builder_tunables()) {
            const std::vector<int64_t> v = values(t);
            p.tunables[t.name] = v[(seed * 2654435761u) % v.size()];
        }
        expect_same_tree(reference, built(s.soup, p), "tunables drawn at " + std::to_string(p.threads) + " threads");
    }
}

// Options and reports take their names and defaults from here, so each must be usable.
TEST(FutureBuilder, TunablesAreWellFormed) {
    for (const Tunable& t : builder_tunables()) {
        const std::string name = t.name;
        EXPECT_FALSE(name.empty());
        EXPECT_EQ(name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-"), std::string::npos) << name;
        EXPECT_LE(t.min_value, t.max_value) << name;
        EXPECT_TRUE((t.default_value >= t.min_value && t.default_value <= t.max_value) ||
                    (t.word && t.default_value == t.word_value)) << name;
        EXPECT_TRUE(t.help && *t.help) << name;
    }
}
