// The locality tools (base/locality): the cache model against hand-computed hit and miss
// sequences, the layout measures on hand-built layouts, the depth-first relayout (same
// structure, same image), and the replay's determinism and ray accounting.
#include "core/build.h"
#include "core/tree_hash.h"
#include "core/verify.h"
#include "locality/cache_model.h"
#include "locality/layout.h"
#include "locality/relayout.h"
#include "locality/replay.h"
#include "render/cpu_reference.h"
#include "render/framing.h"
#include "render/gpu_bvh.h"
#include "scene/generators.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace {

using locality::CacheConfig;
using locality::CacheHierarchy;
using locality::LruCache;

// "h" for a hit, "m" for a miss, one letter per access.
std::string trace(LruCache& c, const std::vector<uint64_t>& lines) {
    std::string out;
    for (uint64_t l : lines) out += c.access(l) ? 'h' : 'm';
    return out;
}

TEST(LruCache, DirectMapped) {
    LruCache c(4 * 64, 1, 64);  // 4 sets of one line: line l goes to set l % 4
    ASSERT_EQ(c.sets(), 4u);
    // 0 and 4 share set 0 and evict each other; 1 and 2 stay.
    EXPECT_EQ(trace(c, {0, 1, 2, 0, 4, 0, 1, 2, 4, 4}), "mmmhmmhhmh");
    EXPECT_EQ(c.accesses(), 10u);
    EXPECT_EQ(c.misses(), 6u);
}

TEST(LruCache, TwoWayEvictsTheLeastRecentlyUsed) {
    LruCache c(4 * 64, 2, 64);  // 2 sets of 2 lines; even lines in set 0
    ASSERT_EQ(c.sets(), 2u);
    // Set 0: 0, 2 fill it; touching 0 makes 2 the least recent, so 4 evicts 2, not 0.
    EXPECT_EQ(trace(c, {0, 2, 0, 4, 0, 2}), "mmhmhm");
    // Now set 0 holds 2 (most recent) and 0; 4 was evicted by 2. Odd lines never interfere.
    EXPECT_EQ(trace(c, {1, 3, 0, 2, 4, 1}), "mmhhmh");
}

TEST(LruCache, FullyAssociativeKeepsTheMostRecentLines) {
    LruCache c(4 * 64, 4, 64);  // one set of 4 lines
    ASSERT_EQ(c.sets(), 1u);
    EXPECT_EQ(trace(c, {10, 20, 30, 40}), "mmmm");
    EXPECT_EQ(trace(c, {10, 50}), "hm");      // 50 evicts 20, the least recent
    EXPECT_EQ(trace(c, {20, 30, 40, 10, 50}), "mmmmm");  // each evicts the next one asked for
    EXPECT_EQ(trace(c, {10, 50, 40, 20}), "hhhm");  // [50, 10, 40, 30] held; 20 evicts 30
}

TEST(LruCache, RejectsShapesItCannotHold) {
    EXPECT_THROW(LruCache(4096, 4, 48), std::invalid_argument);   // line not a power of two
    EXPECT_THROW(LruCache(4096, 0, 64), std::invalid_argument);   // no ways
    EXPECT_THROW(LruCache(1000, 2, 64), std::invalid_argument);   // no whole number of sets
    EXPECT_EQ(LruCache(3 << 20, 16, 128).sets(), 1536u);          // 3 MiB: sets need not be 2^k
}

TEST(CacheHierarchy, SecondLevelSeesOnlyFirstLevelMisses) {
    CacheConfig k = locality::parse_cache_config("t:64:128:1:1K:2:2");  // two 2-line L1s
    CacheHierarchy h(k);
    h.read(0, 0, 48);    // line 0: L1 miss, L2 miss
    h.read(0, 40, 48);   // lines 0 (hit) and 1 (miss, L2 miss)
    h.read(1, 0, 8);     // the other unit: L1 miss, L2 hit
    h.read(0, 128, 8);   // line 2: set 0 of unit 0 (2 sets of 1 line), evicts 0
    h.read(0, 0, 8);     // line 0 again: L1 miss, L2 hit
    EXPECT_EQ(h.l1_accesses(), 6u);
    EXPECT_EQ(h.l1_misses(), 5u);
    EXPECT_EQ(h.l2_accesses(), 5u);
    EXPECT_EQ(h.l2_misses(), 3u);
}

TEST(CacheConfig, ParsesAndNamesTheBadField) {
    const CacheConfig c = locality::parse_cache_config("gpu:128:128K:8:3M:16:16");
    EXPECT_EQ(c.line_bytes, 128u);
    EXPECT_EQ(c.l1_bytes, 128u << 10);
    EXPECT_EQ(c.l2_bytes, 3u << 20);
    EXPECT_EQ(c.l1_units, 16u);
    EXPECT_EQ(locality::to_string(c), "gpu:128:128K:8:3M:16:16");
    EXPECT_EQ(locality::parse_cache_config("c:64:32K:8:1M:16").l1_units, 1u);
    for (const std::string bad : {"gpu:128:128K:8:3M", "gpu:96:128K:8:3M:16", "gpu:128:12x:8:3M:16",
                                  ":64:32K:8:1M:16", "gpu:128:128K:0:3M:16", "gpu:128:100:8:3M:16"}) {
        try {
            locality::parse_cache_config(bad);
            ADD_FAILURE() << bad << " was accepted";
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
        }
    }
}

// ---- layout ------------------------------------------------------------------------------

rt::GpuNode inner(int32_t c0, int32_t c1) {
    rt::GpuNode n{};
    n.child0 = c0;
    n.child1 = c1;
    return n;
}

TEST(Layout, HandBuiltLayouts) {
    rt::GpuBvh dfs;  // 0 -> (1, 2), 1 -> two leaves, 2 -> two leaves: depth-first
    dfs.nodes = {inner(1, 2), inner(~0, ~1), inner(~2, ~3)};
    locality::LayoutMeasures m = locality::measure_layout(dfs);
    EXPECT_EQ(m.inner_nodes, 3u);
    EXPECT_EQ(m.inner_children, 2u);
    EXPECT_DOUBLE_EQ(m.mean_child_distance, 1.5);
    EXPECT_EQ(m.inner_sibling_pairs, 1u);
    EXPECT_DOUBLE_EQ(m.adjacent_siblings_share, 1.0);
    EXPECT_DOUBLE_EQ(m.next_is_child_share, 1.0);

    rt::GpuBvh scattered;  // 0 -> (3, 1), 3 -> (2, leaf), 1 and 2 hold leaves
    scattered.nodes = {inner(3, 1), inner(~0, ~1), inner(~2, ~3), inner(2, ~4)};
    m = locality::measure_layout(scattered);
    EXPECT_EQ(m.inner_children, 3u);
    EXPECT_DOUBLE_EQ(m.mean_child_distance, (3.0 + 1.0 + 1.0) / 3.0);
    EXPECT_DOUBLE_EQ(m.adjacent_siblings_share, 0.0);  // |3 - 1| = 2
    EXPECT_EQ(m.parents_of_inner, 2u);
    EXPECT_DOUBLE_EQ(m.next_is_child_share, 0.5);      // node 0's child 1 is next; node 3's is 2
}

// ---- relayout ----------------------------------------------------------------------------

struct Scene {
    sbvh::TriangleSoup soup;
    sbvh::Tree tree;
};

Scene built(const std::string& kind, uint64_t triangles) {
    Scene s;
    s.soup = scene::generate(kind, 3, triangles);
    s.tree = sbvh::build(s.soup, sbvh::BuildParams{});
    return s;
}

// The same tree with its nodes shuffled (root kept at 0) and a/b kept: another build order.
sbvh::Tree shuffled(const sbvh::Tree& t, uint32_t seed) {
    std::mt19937 rng(seed);
    std::vector<uint32_t> perm(t.nodes.size());
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin() + 1, perm.end(), rng);
    sbvh::Tree out = t;
    for (size_t i = 0; i < t.nodes.size(); ++i) {
        sbvh::Node n = t.nodes[i];
        if (!n.is_leaf()) {
            n.a = perm[n.a];
            n.b = perm[n.b];
        }
        out.nodes[perm[i]] = n;
    }
    return out;
}

TEST(Relayout, DepthFirstKeepsTheTreeAndForgetsTheBuildOrder) {
    const Scene s = built("hairball", 3000);
    const sbvh::Tree other = shuffled(s.tree, 11);
    ASSERT_NE(sbvh::tree_order_hash(other), sbvh::tree_order_hash(s.tree));
    const sbvh::Tree a = locality::relayout_depth_first(s.tree), b = locality::relayout_depth_first(other);
    EXPECT_EQ(sbvh::tree_structure_hash(a), sbvh::tree_structure_hash(s.tree));
    EXPECT_EQ(sbvh::tree_order_hash(a), sbvh::tree_order_hash(b));  // the build order is gone
    EXPECT_EQ(sbvh::tree_order_hash(locality::relayout_depth_first(a)), sbvh::tree_order_hash(a));  // idempotent
    EXPECT_TRUE(sbvh::verify_tree(s.soup, a).ok);
    const rt::GpuBvh g = rt::make_gpu_bvh(a, s.soup);
    EXPECT_DOUBLE_EQ(locality::measure_layout(g).next_is_child_share, 1.0);
    EXPECT_LT(locality::measure_layout(g).mean_child_distance,
              locality::measure_layout(rt::make_gpu_bvh(other, s.soup)).mean_child_distance);
}

TEST(Relayout, RendersTheSameImageBitForBit) {
    const Scene s = built("interior", 6000);
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(s.soup));
    const rt::CameraRays cam = rt::camera_rays(rt::framed_camera(f, 1.0f, "interior"), 32, 32);
    rt::AoParams p = rt::framed_ao_params(f, 32, 32, 4, 0.0, "interior");
    for (const sbvh::Tree& t : {s.tree, shuffled(s.tree, 5)}) {
        const rt::AoImage own = rt::render_cpu(rt::make_gpu_bvh(t, s.soup), cam, p, 2);
        const rt::AoImage dfs = rt::render_cpu(rt::make_gpu_bvh(locality::relayout_depth_first(t), s.soup), cam, p, 2);
        ASSERT_GT(own.primary_hits, 0u);
        EXPECT_EQ(own.pixels, dfs.pixels);
        EXPECT_EQ(own.rays, dfs.rays);
    }
}

TEST(Relayout, EmptyAndLeafTrees) {
    EXPECT_TRUE(locality::relayout_depth_first(sbvh::Tree{}).nodes.empty());
    const Scene s = built("single", 1);
    const sbvh::Tree r = locality::relayout_depth_first(s.tree);
    EXPECT_EQ(sbvh::tree_order_hash(r), sbvh::tree_order_hash(s.tree));
}

// ---- replay ------------------------------------------------------------------------------

TEST(Replay, DeterministicAndCountsTheRaysTheRendererTraces) {
    const Scene s = built("hairball", 4000);
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(s.soup));
    const rt::CameraRays cam = rt::camera_rays(rt::framed_camera(f, 1.5f, "hairball"), 30, 20);
    rt::AoParams p = rt::framed_ao_params(f, 30, 20, 11, 0.0, "hairball");  // 11: a partial AO packet
    const rt::GpuBvh g = rt::make_gpu_bvh(s.tree, s.soup);
    const auto configs = locality::default_cache_configs();
    const locality::LocalityReport a = locality::replay_locality(g, cam, p, 8, 8, configs);
    const locality::LocalityReport b = locality::replay_locality(g, cam, p, 8, 8, configs);
    const rt::AoImage img = rt::render_cpu(g, cam, p, 1);
    EXPECT_EQ(a.rays, img.rays);
    EXPECT_EQ(a.primary_hits, img.primary_hits);
    // Packets: one primary packet per 4 x 2 block (8 x 10 blocks), two AO packets per hit pixel.
    EXPECT_EQ(a.packets, 80u + 2u * img.primary_hits);
    EXPECT_GT(a.node_fetches, a.rays);
    ASSERT_EQ(a.caches.size(), 2u);
    EXPECT_EQ(a.node_fetches, b.node_fetches);
    EXPECT_EQ(a.triangle_fetches, b.triangle_fetches);
    for (size_t c = 0; c < 2; ++c) {
        EXPECT_EQ(a.caches[c].l1_misses, b.caches[c].l1_misses);
        EXPECT_EQ(a.caches[c].l2_misses, b.caches[c].l2_misses);
        EXPECT_EQ(a.caches[c].lines_per_packet, b.caches[c].lines_per_packet);
        EXPECT_LE(a.caches[c].l2_misses, a.caches[c].l1_misses);
        EXPECT_EQ(a.caches[c].l2_accesses, a.caches[c].l1_misses);
        EXPECT_GT(a.caches[c].l1_misses, 0u);
    }
    // A cache with a set for every line of the three buffers misses each line once at most.
    const uint64_t lines =
        (g.nodes.size() * 64 + g.leaves.size() * 8 + g.triangles.size() * 48 + 2 * locality::kBufferAlignment) / 64 + 3;
    ASSERT_LT(lines, 65536u);
    const CacheConfig whole{"whole", 64, 64u << 20, 16, 64u << 20, 16, 1};  // 65536 sets
    const locality::LocalityReport w = locality::replay_locality(g, cam, p, 8, 8, {whole});
    EXPECT_LE(w.caches[0].l1_misses, lines);
    EXPECT_EQ(w.caches[0].l1_misses, w.caches[0].l2_misses);  // compulsory misses only
}

TEST(Replay, RelayoutChangesOnlyWhereTheFetchesGo) {
    const Scene s = built("interior", 6000);
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(s.soup));
    const rt::CameraRays cam = rt::camera_rays(rt::framed_camera(f, 1.0f, "interior"), 24, 24);
    const rt::AoParams p = rt::framed_ao_params(f, 24, 24, 8, 0.0, "interior");
    const auto configs = locality::default_cache_configs();
    const sbvh::Tree other = shuffled(s.tree, 9);
    const locality::LocalityReport own = locality::replay_locality(rt::make_gpu_bvh(other, s.soup), cam, p, 8, 8, configs);
    const locality::LocalityReport dfs = locality::replay_locality(
        rt::make_gpu_bvh(locality::relayout_depth_first(other), s.soup), cam, p, 8, 8, configs);
    const locality::LocalityReport base = locality::replay_locality(
        rt::make_gpu_bvh(locality::relayout_depth_first(s.tree), s.soup), cam, p, 8, 8, configs);
    EXPECT_EQ(own.node_fetches, dfs.node_fetches);  // the same nodes are visited
    EXPECT_EQ(own.triangle_fetches, dfs.triangle_fetches);
    // A shuffled order scatters the nodes: more lines per packet than depth-first.
    EXPECT_GT(own.caches[1].lines_per_packet, dfs.caches[1].lines_per_packet);
    // Two build orders of one tree, relaid out, are indistinguishable.
    EXPECT_EQ(base.caches[1].l1_misses, dfs.caches[1].l1_misses);
    EXPECT_EQ(base.caches[0].l2_misses, dfs.caches[0].l2_misses);
}

}  // namespace
