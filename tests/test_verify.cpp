// The verifier, the dump format and core/intersect.h, on hand-built trees only: nothing
// here depends on sbvh::build being right.
#include "app/dump.h"
#include "core/verify.h"
#include "core/intersect.h"
#include "core/tree.h"
#include "temp_files.h"

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <string>

namespace {

using sbvh::Bounds;
using sbvh::Node;
using sbvh::Tree;
using sbvh::Triangle;
using sbvh::TriangleSoup;
using glm::vec3;

constexpr float kInf = std::numeric_limits<float>::infinity();

Triangle tri(vec3 a, vec3 b, vec3 c) { return Triangle{{a, b, c}}; }

Bounds box(vec3 lo, vec3 hi) {
    Bounds b;
    b.lo = lo;
    b.hi = hi;
    return b;
}

Node leaf(const Bounds& b, uint32_t first, uint32_t count) {
    Node n;
    n.box = b;
    n.a = first;
    n.count = count;
    return n;
}

Node inner(const Bounds& b, uint32_t left, uint32_t right) {
    Node n;
    n.box = b;
    n.a = left;
    n.b = right;
    return n;
}

std::string all_errors(const sbvh::VerifyReport& r) {
    std::string s;
    for (const std::string& e : r.errors) s += e + "\n";
    return s;
}

// True when some recorded error contains every one of the fragments.
bool has_error(const sbvh::VerifyReport& r, std::initializer_list<const char*> fragments) {
    for (const std::string& e : r.errors) {
        bool all = true;
        for (const char* f : fragments) all = all && e.find(f) != std::string::npos;
        if (all) return true;
    }
    return false;
}

// A plain object-median BVH, enough to give the verifier correct trees of any size.
Tree median_tree(const TriangleSoup& soup, uint32_t max_leaf = 4) {
    Tree t;
    for (uint32_t i = 0; i < soup.size(); ++i)
        if (soup[i].is_finite()) t.references.push_back(i);
    if (t.references.empty()) return t;
    struct Task {
        uint32_t node, begin, end;
    };
    std::vector<Task> stack{{0, 0, uint32_t(t.references.size())}};
    t.nodes.emplace_back();
    auto centroid = [&](uint32_t id, int axis) {
        const Triangle& tr = soup[id];
        return double(tr.v[0][axis]) + double(tr.v[1][axis]) + double(tr.v[2][axis]);
    };
    while (!stack.empty()) {
        const Task task = stack.back();
        stack.pop_back();
        Bounds b, cb;
        for (uint32_t k = task.begin; k < task.end; ++k) {
            b.grow(soup[t.references[k]].bounds());
            cb.grow(vec3(float(centroid(t.references[k], 0)), float(centroid(t.references[k], 1)),
                         float(centroid(t.references[k], 2))));
        }
        t.nodes[task.node].box = b;
        if (task.end - task.begin <= max_leaf) {
            t.nodes[task.node].a = task.begin;
            t.nodes[task.node].count = task.end - task.begin;
            continue;
        }
        const vec3 ext = cb.hi - cb.lo;
        const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
        const uint32_t mid = (task.begin + task.end) / 2;
        std::nth_element(t.references.begin() + task.begin, t.references.begin() + mid,
                         t.references.begin() + task.end,
                         [&](uint32_t x, uint32_t y) { return centroid(x, axis) < centroid(y, axis); });
        const uint32_t first = uint32_t(t.nodes.size());
        t.nodes[task.node].a = first;
        t.nodes[task.node].b = first + 1;
        t.nodes.emplace_back();
        t.nodes.emplace_back();
        stack.push_back({first, task.begin, mid});
        stack.push_back({first + 1, mid, task.end});
    }
    return t;
}

TriangleSoup random_soup(uint32_t n, uint32_t seed, float scale = 1.0f, float size = 0.1f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> pos(-1.0f, 1.0f), off(-size, size);
    TriangleSoup soup;
    for (uint32_t i = 0; i < n; ++i) {
        const vec3 c(pos(rng), pos(rng), pos(rng));
        soup.push_back(tri(scale * c, scale * (c + vec3(off(rng), off(rng), off(rng))),
                           scale * (c + vec3(off(rng), off(rng), off(rng)))));
    }
    return soup;
}

// Two triangles in [0, 1]^3 and [1, 2] x [0, 1] x [0, 1]: a root and two leaves.
struct ThreeNodes {
    TriangleSoup soup = {tri({0.1f, 0.1f, 0.5f}, {0.9f, 0.1f, 0.5f}, {0.5f, 0.9f, 0.5f}),
                         tri({1.1f, 0.1f, 0.2f}, {1.9f, 0.2f, 0.8f}, {1.5f, 0.9f, 0.5f}),
                         tri({1.2f, 0.5f, 0.1f}, {1.8f, 0.5f, 0.1f}, {1.5f, 0.5f, 0.9f})};
    Tree tree;
    ThreeNodes() {
        tree.nodes = {inner(box({0, 0, 0}, {2, 1, 1}), 1, 2), leaf(box({0, 0, 0}, {1, 1, 1}), 0, 1),
                      leaf(box({1, 0, 0}, {2, 1, 1}), 1, 2)};
        tree.references = {0, 1, 2};
    }
};

// ---------------------------------------------------------------------------------------
// Correct trees pass.

TEST(Verify, SingleLeaf) {
    const TriangleSoup soup = {tri({0, 0, 0}, {1, 0, 0}, {0, 1, 0}), tri({0, 0, 1}, {1, 1, 1}, {0, 1, 0.5f})};
    Tree tree;
    tree.nodes = {leaf(box({0, 0, 0}, {1, 1, 1}), 0, 2)};
    tree.references = {1, 0};
    const sbvh::VerifyReport r = sbvh::verify_tree(soup, tree);
    EXPECT_TRUE(r.ok) << all_errors(r);
    EXPECT_EQ(r.nodes, 1u);
    EXPECT_EQ(r.leaves, 1u);
    EXPECT_EQ(r.depth, 1u);
    EXPECT_DOUBLE_EQ(r.sah, 2.0);  // Ci * N for a lone leaf
    EXPECT_EQ(r.rays_checked, 2000u);
    EXPECT_GT(r.rays_hit, 0u);
    EXPECT_EQ(r.points_checked, 2u * (7 + 8));
}

TEST(Verify, ThreeNodeTree) {
    ThreeNodes t;
    const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
    EXPECT_TRUE(r.ok) << all_errors(r);
    EXPECT_EQ(r.nodes, 3u);
    EXPECT_EQ(r.leaves, 2u);
    EXPECT_EQ(r.depth, 2u);
    EXPECT_EQ(r.references, 3u);
    EXPECT_NEAR(r.sah, 2.8, 1e-12);
    EXPECT_GT(r.rays_hit, 0u);
}

// One triangle cut by the plane x = 1, as a spatial split does: each leaf bounds its part.
struct ClippedTriangle {
    TriangleSoup soup = {tri({0, 0, 0}, {2, 0, 0}, {0, 2, 0}), tri({0.2f, 0.2f, 0.5f}, {0.4f, 0.2f, 0.5f}, {0.2f, 0.4f, 0.5f})};
    Tree tree;
    ClippedTriangle() {
        tree.nodes = {inner(box({0, 0, 0}, {2, 2, 0.5f}), 1, 2), leaf(box({0, 0, 0}, {1, 2, 0.5f}), 0, 2),
                      leaf(box({1, 0, 0}, {2, 1, 0}), 2, 1)};
        tree.references = {0, 1, 0};
    }
};

TEST(Verify, ClippedTriangleAcrossTwoLeaves) {
    ClippedTriangle c;
    sbvh::VerifyOptions opt;
    opt.samples_per_triangle = 200;
    const sbvh::VerifyReport r = sbvh::verify_tree(c.soup, c.tree, opt);
    EXPECT_TRUE(r.ok) << all_errors(r);
    EXPECT_EQ(r.references, 3u);
}

TEST(Verify, EmptyTreeForEmptyOrNonFiniteInput) {
    EXPECT_TRUE(sbvh::verify_tree({}, Tree{}).ok);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const TriangleSoup bad = {tri({nan, 0, 0}, {1, 0, 0}, {0, 1, 0}), tri({kInf, 0, 0}, {1, 0, 0}, {0, 1, 0})};
    const sbvh::VerifyReport r = sbvh::verify_tree(bad, Tree{});
    EXPECT_TRUE(r.ok) << all_errors(r);
    EXPECT_EQ(r.skipped_triangles, 2u);

    const TriangleSoup good = {tri({0, 0, 0}, {1, 0, 0}, {0, 1, 0})};
    const sbvh::VerifyReport e = sbvh::verify_tree(good, Tree{});
    EXPECT_FALSE(e.ok);
    EXPECT_TRUE(has_error(e, {"no nodes", "1 finite triangles"})) << all_errors(e);
}

TEST(Verify, NonFiniteTrianglesMayBeAbsent) {
    TriangleSoup soup = random_soup(200, 3);
    soup[17].v[1].y = std::numeric_limits<float>::quiet_NaN();
    soup[90].v[0].x = -kInf;
    const Tree tree = median_tree(soup);
    const sbvh::VerifyReport r = sbvh::verify_tree(soup, tree);
    EXPECT_TRUE(r.ok) << all_errors(r);
    EXPECT_EQ(r.skipped_triangles, 2u);
}

TEST(Verify, RandomSceneWithMedianTree) {
    const TriangleSoup soup = random_soup(3000, 1);
    const Tree tree = median_tree(soup);
    sbvh::VerifyOptions opt;
    opt.rays = 4000;
    const sbvh::VerifyReport r = sbvh::verify_tree(soup, tree, opt);
    EXPECT_TRUE(r.ok) << all_errors(r);
    EXPECT_EQ(r.rays_checked, 4000u);
    EXPECT_GT(r.rays_hit, 2000u);  // three quarters of the rays aim at triangles
    EXPECT_EQ(r.nodes, tree.nodes.size());
    EXPECT_NEAR(r.sah, sbvh::sah_cost(tree), 1e-9 * r.sah);
}

// Stiff input: huge and tiny coordinates, flat scenes, degenerate triangles.
TEST(Verify, StiffScenes) {
    struct Case {
        const char* name;
        TriangleSoup soup;
    };
    std::vector<Case> cases;
    cases.push_back({"1e30", random_soup(500, 2, 1e30f)});
    cases.push_back({"1e-30", random_soup(500, 3, 1e-30f)});
    cases.push_back({"1e18", random_soup(500, 4, 1e18f)});
    {
        // Everything in the plane z = 0.25: flat boxes everywhere, large triangles too.
        TriangleSoup s = random_soup(500, 5, 1.0f, 0.6f);
        for (Triangle& t : s)
            for (vec3& v : t.v) v.z = 0.25f;
        cases.push_back({"coplanar", s});
    }
    {
        // A tilted plane: coplanar, but no box is flat.
        TriangleSoup s = random_soup(500, 6, 1.0f, 0.3f);
        for (Triangle& t : s)
            for (vec3& v : t.v) v.z = 0.3f * v.x - 0.7f * v.y;
        cases.push_back({"tilted plane", s});
    }
    {
        // Zero-area triangles: points, and segments along the axes and diagonals.
        TriangleSoup s = random_soup(300, 7);
        for (size_t i = 0; i < s.size(); ++i) {
            if (i % 3 == 0) s[i].v[1] = s[i].v[2] = s[i].v[0];
            if (i % 3 == 1) s[i].v[2] = 0.5f * (s[i].v[0] + s[i].v[1]);
        }
        cases.push_back({"zero area", s});
    }
    {
        // A large axis-aligned floor in few big triangles plus small clutter near it.
        TriangleSoup s = random_soup(300, 8, 1.0f, 0.05f);
        for (Triangle& t : s)
            for (vec3& v : t.v) v.z = 0.02f + 0.05f * (v.z + 1.0f);
        for (int i = 0; i < 16; ++i) {
            const float x0 = -100.0f + 50.0f * float(i % 4), y0 = -100.0f + 50.0f * float(i / 4);
            s.push_back(tri({x0, y0, 0}, {x0 + 50, y0, 0}, {x0 + 50, y0 + 50, 0}));
            s.push_back(tri({x0, y0, 0}, {x0 + 50, y0 + 50, 0}, {x0, y0 + 50, 0}));
        }
        cases.push_back({"floor", s});
    }
    {
        // Dense needles and slivers: the triangle test's t is least accurate on them.
        TriangleSoup s = random_soup(3000, 9, 1.0f, 0.3f);
        for (size_t i = 0; i < s.size(); ++i) {
            s[i].v[1] = s[i].v[0] + (i % 2 ? 1e-4f : 1e-6f) * (s[i].v[1] - s[i].v[0]);
            if (i % 3 == 0) s[i].v[2] = 0.5f * (s[i].v[0] + s[i].v[2]) + vec3(1e-5f, 0.0f, 0.0f);
        }
        cases.push_back({"needles", s});
    }
    for (const Case& c : cases) {
        const Tree tree = median_tree(c.soup, 2);
        sbvh::VerifyOptions opt;
        opt.rays = 3000;
        const sbvh::VerifyReport r = sbvh::verify_tree(c.soup, tree, opt);
        EXPECT_TRUE(r.ok) << c.name << ":\n" << all_errors(r);
        EXPECT_EQ(r.rays_checked, 3000u) << c.name;
        EXPECT_GT(r.rays_hit, 500u) << c.name;  // scaled, so huge and tiny scenes are hit too
    }
}

// ---------------------------------------------------------------------------------------
// Each corruption is found and named.

TEST(Verify, ChildBoxOutsideParent) {
    ThreeNodes t;
    t.tree.nodes[0].box.hi.x = 1.5f;
    const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(has_error(r, {"node 2:", "not inside its parent node 0"})) << all_errors(r);
}

TEST(Verify, UnreferencedTriangle) {
    ThreeNodes t;
    t.soup.push_back(tri({0.2f, 0.2f, 0.2f}, {0.3f, 0.2f, 0.2f}, {0.2f, 0.3f, 0.2f}));
    const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(has_error(r, {"triangle 3: referenced by no leaf"})) << all_errors(r);
}

TEST(Verify, ReferenceIdOutOfRange) {
    ThreeNodes t;
    t.tree.references[2] = 7;
    const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(has_error(r, {"node 2:", "slot 2", "triangle id 7", "3 triangles"})) << all_errors(r);
}

TEST(Verify, TriangleTwiceInOneLeaf) {
    ThreeNodes t;
    t.tree.references[2] = 1;
    const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
    EXPECT_TRUE(has_error(r, {"node 2: references triangle 1 twice"})) << all_errors(r);
    EXPECT_TRUE(has_error(r, {"triangle 2: referenced by no leaf"})) << all_errors(r);
}

TEST(Verify, CycleAndNodeReachedTwice) {
    {
        ThreeNodes t;
        t.tree.nodes[2] = inner(t.tree.nodes[2].box, 0, 1);  // back to the root
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        EXPECT_FALSE(r.ok);
        EXPECT_TRUE(has_error(r, {"node 2: child 0 is the root"})) << all_errors(r);
        EXPECT_TRUE(has_error(r, {"node 2: child 1 was already reached from node 0"})) << all_errors(r);
        EXPECT_EQ(r.rays_checked, 0u);  // no traversal of a broken tree
    }
    {
        ThreeNodes t;
        t.tree.nodes[0].b = 1;
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        EXPECT_TRUE(has_error(r, {"node 0: both children are node 1"})) << all_errors(r);
        EXPECT_TRUE(has_error(r, {"node 2: not reachable from the root"})) << all_errors(r);
    }
    {
        // root -> 1, 2; 1 -> 3, 4; then 1 -> 3, 2 shares node 2 between two parents.
        const TriangleSoup soup = random_soup(3, 9);
        Tree tree;
        Bounds all;
        for (const Triangle& tr : soup) all.grow(tr.bounds());
        tree.nodes = {inner(all, 1, 2), inner(all, 3, 4), leaf(all, 0, 1), leaf(all, 1, 1), leaf(all, 2, 1)};
        tree.references = {0, 1, 2};
        EXPECT_TRUE(sbvh::verify_tree(soup, tree).ok);
        tree.nodes[1].b = 2;
        const sbvh::VerifyReport r = sbvh::verify_tree(soup, tree);
        EXPECT_TRUE(has_error(r, {"child 2 was already reached"})) << all_errors(r);
        EXPECT_TRUE(has_error(r, {"node 4: not reachable"})) << all_errors(r);
    }
    {
        ThreeNodes t;
        t.tree.nodes[0].b = 9;
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        EXPECT_TRUE(has_error(r, {"node 0: child 9 out of range (3 nodes)"})) << all_errors(r);
    }
}

TEST(Verify, LeafBoxMissesSampledPoint) {
    {
        ThreeNodes t;
        t.tree.nodes[1].box.hi.y = 0.85f;  // vertex 2 of triangle 0 is at y = 0.9
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        EXPECT_FALSE(r.ok);
        EXPECT_TRUE(has_error(r, {"triangle 0: vertex 2", "(node 1)"})) << all_errors(r);
    }
    {
        // The right part of the clipped triangle loses its top: only interior points fall
        // outside, and only samples find them.
        ClippedTriangle c;
        c.tree.nodes[2].box.hi.y = 0.5f;
        sbvh::VerifyOptions opt;
        opt.samples_per_triangle = 200;
        const sbvh::VerifyReport r = sbvh::verify_tree(c.soup, c.tree, opt);
        EXPECT_FALSE(r.ok);
        EXPECT_TRUE(has_error(r, {"triangle 0: random point", "nodes 1, 2"})) << all_errors(r);
    }
    {
        // One ulp is enough.
        ThreeNodes t;
        t.tree.nodes[2].box.lo.x = std::nextafter(1.1f, 2.0f);
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        t.tree.nodes[2].box.lo.x = 1.1f;
        EXPECT_TRUE(has_error(r, {"triangle 1: vertex 0", "(node 2)"})) << all_errors(r);
    }
}

TEST(Verify, CountMismatch) {
    {
        ThreeNodes t;
        t.tree.references.push_back(0);  // a slot no leaf owns
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        EXPECT_FALSE(r.ok);
        EXPECT_TRUE(has_error(r, {"leaves hold 3 references, the reference array has 4"})) << all_errors(r);
    }
    {
        ThreeNodes t;
        t.tree.nodes[1].count = 2;  // overlaps node 2's range
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        EXPECT_TRUE(has_error(r, {"also belongs to node"})) << all_errors(r);
        EXPECT_TRUE(has_error(r, {"leaves hold 4 references"})) << all_errors(r);
    }
    {
        ThreeNodes t;
        t.tree.nodes[2].count = 3;  // runs past the array
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        EXPECT_TRUE(has_error(r, {"node 2: leaf references [1, 4) run past the 3 references"})) << all_errors(r);
    }
    {
        ThreeNodes t;
        t.tree.nodes.push_back(leaf(box({0, 0, 0}, {1, 1, 1}), 0, 1));  // detached extra node
        const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
        EXPECT_TRUE(has_error(r, {"node 3: not reachable from the root"})) << all_errors(r);
    }
}

TEST(Verify, NaNBox) {
    ThreeNodes t;
    t.tree.nodes[1].box.lo.y = std::numeric_limits<float>::quiet_NaN();
    const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree);
    EXPECT_FALSE(r.ok);
    EXPECT_TRUE(has_error(r, {"node 1: NaN in its box"})) << all_errors(r);
}

TEST(Verify, ErrorsAreCappedButCounted) {
    const TriangleSoup soup = random_soup(100, 10);
    Tree tree = median_tree(soup, 1);
    for (Node& n : tree.nodes)
        if (n.is_leaf()) n.box = box({5, 5, 5}, {6, 6, 6});
    const sbvh::VerifyReport r = sbvh::verify_tree(soup, tree);
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.errors.size(), sbvh::VerifyReport::kMaxErrors);
    EXPECT_GT(r.error_count, 100u);
    const std::string s = sbvh::format_summary(r);
    EXPECT_EQ(s.rfind("FAILED: ", 0), 0u) << s;
    EXPECT_NE(s.find("more"), std::string::npos) << s;
}

TEST(Verify, SummaryLine) {
    ThreeNodes t;
    sbvh::VerifyOptions opt;
    opt.rays = 10;
    opt.samples_per_triangle = 0;
    const std::string s = sbvh::format_summary(sbvh::verify_tree(t.soup, t.tree, opt));
    EXPECT_EQ(s, "OK: 3 nodes, 2 leaves, SAH 2.8, 10 rays, 21 points");
}

// ---------------------------------------------------------------------------------------
// SAH and shape, by hand.

TEST(TreeMetrics, HandComputedSah) {
    // A(root) = 2 (2*1 + 1*1 + 1*2) = 10, A(leaf) = 6 each, leaves of 1 and 2 references:
    // (Ct * 10 + Ci * (1 * 6 + 2 * 6)) / 10.
    ThreeNodes t;
    EXPECT_NEAR(sbvh::sah_cost(t.tree), 2.8, 1e-12);
    EXPECT_NEAR(sbvh::sah_cost(t.tree, 2.0, 3.0), 7.4, 1e-12);
    const sbvh::TreeShape s = sbvh::tree_shape(t.tree);
    EXPECT_EQ(s.nodes, 3u);
    EXPECT_EQ(s.leaves, 2u);
    EXPECT_EQ(s.depth, 2u);
    EXPECT_EQ(s.largest_leaf, 2u);
    EXPECT_EQ(s.references, 3u);

    sbvh::VerifyOptions opt;
    opt.traversal_cost = 2.0;
    opt.intersection_cost = 3.0;
    const sbvh::VerifyReport r = sbvh::verify_tree(t.soup, t.tree, opt);
    EXPECT_TRUE(r.ok) << all_errors(r);
    EXPECT_NEAR(r.sah, 7.4, 1e-12);
}

TEST(TreeMetrics, Degenerate) {
    EXPECT_EQ(sbvh::sah_cost(Tree{}), 0.0);
    EXPECT_EQ(sbvh::tree_shape(Tree{}).depth, 0u);
    Tree point;
    point.nodes = {leaf(box({1, 1, 1}, {1, 1, 1}), 0, 3)};
    point.references = {0, 1, 2};
    EXPECT_EQ(sbvh::sah_cost(point), 0.0);  // zero root area
    EXPECT_EQ(sbvh::tree_shape(point).depth, 1u);
    Tree single;
    single.nodes = {leaf(box({0, 0, 0}, {1, 2, 3}), 0, 3)};
    single.references = {0, 1, 2};
    EXPECT_DOUBLE_EQ(sbvh::sah_cost(single, 1.0, 1.5), 4.5);
    // Huge boxes: areas in double stay finite.
    Tree huge;
    huge.nodes = {leaf(box(vec3(-3e38f), vec3(3e38f)), 0, 1)};
    huge.references = {0};
    EXPECT_DOUBLE_EQ(sbvh::sah_cost(huge), 1.0);
}

TEST(TreeMetrics, MalformedTreesThrow) {
    // sah_cost and tree_shape walk with core/tree_walk.h, which names the fault (more cases
    // in test_tree_hash.cpp); the verifier reports such trees instead (above).
    ThreeNodes t;
    t.tree.nodes[2] = inner(t.tree.nodes[2].box, 0, 1);
    EXPECT_THROW(sbvh::tree_shape(t.tree), std::runtime_error);
    EXPECT_THROW(sbvh::sah_cost(t.tree), std::runtime_error);
    t.tree.nodes[0].a = 1000;
    EXPECT_THROW(sbvh::tree_shape(t.tree), std::runtime_error);
}

TEST(TreeMetrics, DeepTree) {
    // A 200000-deep caterpillar (inner node 2i has leaf 2i + 1 and next node 2i + 2):
    // recursion would overflow the stack.
    const uint32_t depth = 200000;
    Tree tree;
    for (uint32_t i = 0; i + 1 < depth; ++i) {
        tree.nodes.push_back(inner(box({0, 0, 0}, {1, 1, 1}), 2 * i + 1, 2 * i + 2));
        tree.nodes.push_back(leaf(box({0, 0, 0}, {1, 1, 1}), i, 1));
    }
    tree.nodes.push_back(leaf(box({0, 0, 0}, {1, 1, 1}), depth - 1, 1));
    tree.references.resize(depth, 0);
    const sbvh::TreeShape s = sbvh::tree_shape(tree);
    EXPECT_EQ(s.nodes, 2 * depth - 1);
    EXPECT_EQ(s.depth, depth);
    EXPECT_EQ(s.leaves, depth);
}

// ---------------------------------------------------------------------------------------
// Dumps.

// A folder of its own per test: ctest runs the tests of this file as concurrent processes.
std::filesystem::path dump_dir() {
    const std::filesystem::path dir = std::filesystem::path(SBVH_TEST_TMP) / "dump" /
                                      ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir);
    return dir;
}

std::string tmp_path(const std::string& name) {
    return (dump_dir() / name).string();
}

std::string read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
}

template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

template <typename F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "(no exception)";
}

TEST(Dump, RoundTripIsBitwise) {
    TriangleSoup soup = random_soup(1000, 11);
    Tree tree = median_tree(soup);
    // Bits that a value-based copy could lose: a NaN payload, -0, infinities, denormals.
    uint32_t payload = 0x7fc12345u;
    std::memcpy(&soup[3].v[1].x, &payload, 4);
    soup[4].v[0].y = -0.0f;
    soup[5].v[2].z = std::numeric_limits<float>::denorm_min();
    tree.nodes.back().box.hi.z = kInf;
    tree.nodes.back().box.lo.x = -kInf;
    tree.nodes.back().b = 0xdeadbeefu;  // unused in leaves, still kept

    const std::string path = tmp_path("roundtrip.sbvhdump");
    app::write_dump(path, soup, tree);
    EXPECT_TRUE(leftover_temporaries(dump_dir()).empty());
    const std::string bytes = read_bytes(path);
    ASSERT_EQ(bytes.size(), 24 + 36 * soup.size() + 36 * tree.nodes.size() + 4 * tree.references.size());
    EXPECT_EQ(bytes.substr(0, 8), "SBVHDUMP");
    EXPECT_EQ(bytes[8], 1);  // version, little-endian
    EXPECT_EQ(bytes[9], 0);
    uint32_t n_tri;
    std::memcpy(&n_tri, bytes.data() + 12, 4);  // host is little-endian here
    EXPECT_EQ(n_tri, soup.size());

    const app::Dump d = app::read_dump(path);
    ASSERT_EQ(d.triangles.size(), soup.size());
    ASSERT_EQ(d.tree.nodes.size(), tree.nodes.size());
    EXPECT_TRUE(same_bits(d.triangles, soup));
    EXPECT_TRUE(same_bits(d.tree.references, tree.references));
    for (size_t i = 0; i < tree.nodes.size(); ++i) {
        EXPECT_EQ(std::memcmp(&d.tree.nodes[i].box, &tree.nodes[i].box, sizeof(Bounds)), 0) << i;
        EXPECT_EQ(d.tree.nodes[i].a, tree.nodes[i].a);
        EXPECT_EQ(d.tree.nodes[i].b, tree.nodes[i].b);
        EXPECT_EQ(d.tree.nodes[i].count, tree.nodes[i].count);
    }
    const std::string again = tmp_path("roundtrip2.sbvhdump");
    app::write_dump(again, d.triangles, d.tree);
    EXPECT_EQ(read_bytes(again), bytes);

    const std::string empty = tmp_path("empty.sbvhdump");
    app::write_dump(empty, {}, Tree{});
    EXPECT_EQ(read_bytes(empty).size(), 24u);
    EXPECT_TRUE(app::read_dump(empty).tree.nodes.empty());
}

TEST(Dump, BadFilesNameTheFile) {
    const TriangleSoup soup = random_soup(10, 12);
    const Tree tree = median_tree(soup);
    const std::string path = tmp_path("bad.sbvhdump");
    app::write_dump(path, soup, tree);
    const std::string good = read_bytes(path);

    write_bytes(path, good.substr(0, good.size() - 3));
    std::string e = error_of([&] { app::read_dump(path); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << e;
    EXPECT_NE(e.find("expected " + std::to_string(good.size())), std::string::npos) << e;
    EXPECT_NE(e.find("found " + std::to_string(good.size() - 3)), std::string::npos) << e;

    write_bytes(path, good.substr(0, 10));
    e = error_of([&] { app::read_dump(path); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << e;

    write_bytes(path, good + "x");
    e = error_of([&] { app::read_dump(path); });
    EXPECT_NE(e.find(path), std::string::npos) << e;

    std::string bad = good;
    bad[0] = 'X';
    write_bytes(path, bad);
    e = error_of([&] { app::read_dump(path); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find("magic"), std::string::npos) << e;

    bad = good;
    bad[8] = 2;
    write_bytes(path, bad);
    e = error_of([&] { app::read_dump(path); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find("version 2"), std::string::npos) << e;

    bad = good;
    bad[12] = char(0xff);  // a header that claims far more triangles than the file holds
    bad[15] = char(0x7f);
    write_bytes(path, bad);
    e = error_of([&] { app::read_dump(path); });
    EXPECT_NE(e.find("truncated"), std::string::npos) << e;

    const std::string missing = tmp_path("no-such-dir/x.sbvhdump");
    e = error_of([&] { app::read_dump(missing); });
    EXPECT_NE(e.find(missing), std::string::npos) << e;
    e = error_of([&] { app::write_dump(missing, soup, tree); });
    EXPECT_NE(e.find(missing), std::string::npos) << e;
    EXPECT_FALSE(std::filesystem::exists(tmp_path("no-such-dir")));
    // A folder where the dump should go: the rename fails, and the temporary goes too.
    const std::string blocked = tmp_path("blocked.sbvhdump");
    std::filesystem::create_directories(blocked + "/inside");
    e = error_of([&] { app::write_dump(blocked, soup, tree); });
    EXPECT_NE(e.find(blocked), std::string::npos) << e;
    EXPECT_TRUE(leftover_temporaries(dump_dir()).empty());
}

TEST(Dump, VerifiesAfterReading) {
    const TriangleSoup soup = random_soup(300, 13);
    const std::string path = tmp_path("verify.sbvhdump");
    app::write_dump(path, soup, median_tree(soup));
    const app::Dump d = app::read_dump(path);
    const sbvh::VerifyReport r = sbvh::verify_tree(d.triangles, d.tree);
    EXPECT_TRUE(r.ok) << all_errors(r);
}

// ---------------------------------------------------------------------------------------
// core/intersect.h

int count_hits(const TriangleSoup& mesh, const sbvh::Ray& ray, float* t_first = nullptr) {
    const sbvh::WatertightRay wr(ray);
    int hits = 0;
    float best = ray.tmax;
    for (const Triangle& t : mesh) {
        float th, u, v;
        if (sbvh::intersect_triangle(wr, t.v[0], t.v[1], t.v[2], ray.tmax, th, u, v)) {
            ++hits;
            best = std::min(best, th);
        }
    }
    if (t_first) *t_first = best;
    return hits;
}

TriangleSoup octahedron() {
    const vec3 px(1, 0, 0), nx(-1, 0, 0), py(0, 1, 0), ny(0, -1, 0), pz(0, 0, 1), nz(0, 0, -1);
    return {tri(px, py, pz), tri(py, nx, pz), tri(nx, ny, pz), tri(ny, px, pz),
            tri(py, px, nz), tri(nx, py, nz), tri(ny, nx, nz), tri(px, ny, nz)};
}

// The cube [-1, 1]^3, each face a 4 x 4 grid of quads cut along a diagonal.
TriangleSoup subdivided_cube(std::vector<vec3>* vertices, std::vector<vec3>* edge_midpoints) {
    TriangleSoup mesh;
    const int n = 4;
    for (int axis = 0; axis < 3; ++axis)
        for (float side : {-1.0f, 1.0f}) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            auto p = [&](int i, int j) {
                vec3 q;
                q[axis] = side;
                q[u] = -1.0f + 2.0f * float(i) / n;
                q[v] = -1.0f + 2.0f * float(j) / n;
                return q;
            };
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    mesh.push_back(tri(p(i, j), p(i + 1, j), p(i + 1, j + 1)));
                    mesh.push_back(tri(p(i, j), p(i + 1, j + 1), p(i, j + 1)));
                }
        }
    for (const Triangle& t : mesh)
        for (int k = 0; k < 3; ++k) {
            vertices->push_back(t.v[k]);
            edge_midpoints->push_back(0.5f * (t.v[k] + t.v[(k + 1) % 3]));
        }
    return mesh;
}

TEST(Intersect, OctahedronVerticesAndEdgesFromCenter) {
    const TriangleSoup mesh = octahedron();
    std::vector<vec3> targets;
    for (const Triangle& t : mesh)
        for (int k = 0; k < 3; ++k) {
            targets.push_back(t.v[k]);
            targets.push_back(0.5f * (t.v[k] + t.v[(k + 1) % 3]));
            targets.push_back((t.v[0] + t.v[1] + t.v[2]) / 3.0f);
        }
    for (const vec3& target : targets)
        for (float scale : {1.0f, 1e-20f, 3e15f}) {
            const sbvh::Ray ray{vec3(0.0f), scale * target, 0.0f, kInf};
            float t;
            EXPECT_GE(count_hits(mesh, ray, &t), 1) << target.x << " " << target.y << " " << target.z;
            EXPECT_NEAR(t * scale, 1.0f, 1e-5f);
        }
}

TEST(Intersect, SubdividedCubeHasNoCracks) {
    std::vector<vec3> vertices, midpoints;
    const TriangleSoup mesh = subdivided_cube(&vertices, &midpoints);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> inside(-0.99f, 0.99f);
    std::vector<vec3> origins = {vec3(0.0f), vec3(0.5f, 0.0f, 0.0f), vec3(0.25f, -0.5f, 0.75f)};
    for (int i = 0; i < 12; ++i) origins.push_back(vec3(inside(rng), inside(rng), inside(rng)));
    int rays = 0;
    for (const vec3& o : origins)
        for (const std::vector<vec3>* targets : {&vertices, &midpoints})
            for (const vec3& target : *targets) {
                const sbvh::Ray ray{o, target - o, 0.0f, kInf};
                float t;
                ASSERT_GE(count_hits(mesh, ray, &t), 1)
                    << "from " << o.x << " " << o.y << " " << o.z << " to " << target.x << " " << target.y << " " << target.z;
                const vec3 p = o + t * (target - o);
                EXPECT_LT(glm::length(p - target), 1e-5f);
                ++rays;
            }
    EXPECT_GT(rays, 10000);
}

// A closed, irregular mesh: a subdivided icosahedron with jittered vertices, rotated off the
// axes. Rays from inside in every direction must find it.
TEST(Intersect, JitteredSphereIsClosed) {
    std::vector<vec3> v;
    std::vector<std::array<int, 3>> f;
    const float g = (1.0f + std::sqrt(5.0f)) / 2.0f;
    v = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
         {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
         {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
         {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (int level = 0; level < 3; ++level) {
        std::vector<std::array<int, 3>> next;
        std::map<std::pair<int, int>, int> mid;
        auto midpoint = [&](int a, int b) {
            const auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            v.push_back(0.5f * (v[size_t(a)] + v[size_t(b)]));
            return mid[key] = int(v.size() - 1);
        };
        for (const auto& t : f) {
            const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
            next.push_back({t[0], ab, ca});
            next.push_back({t[1], bc, ab});
            next.push_back({t[2], ca, bc});
            next.push_back({ab, bc, ca});
        }
        f = next;
    }
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> jitter(0.9f, 1.1f), unit(-1.0f, 1.0f);
    for (vec3& p : v) p = glm::normalize(p) * jitter(rng) * 3.7f + vec3(0.3f, -1.1f, 2.9f);
    TriangleSoup mesh;
    for (const auto& t : f) mesh.push_back(tri(v[size_t(t[0])], v[size_t(t[1])], v[size_t(t[2])]));
    for (int i = 0; i < 3000; ++i) {
        const vec3 o = vec3(0.3f, -1.1f, 2.9f) + 2.5f * vec3(unit(rng), unit(rng), unit(rng)) / 1.8f;
        // Aim at vertices (shared by five or six triangles) and at random directions.
        const vec3 d = i % 2 ? v[size_t(i) % v.size()] - o : vec3(unit(rng), unit(rng), unit(rng));
        ASSERT_GE(count_hits(mesh, sbvh::Ray{o, d, 0.0f, kInf}), 1) << i;
    }
}

TEST(Intersect, IntervalIsOpenAndBothFacesHit) {
    const vec3 a(-1, -1, 1), b(1, -1, 1), c(0, 1, 1);
    const sbvh::WatertightRay wr(sbvh::Ray{vec3(0.0f), vec3(0, 0, 1), 0.0f, kInf});
    float t, u, v;
    ASSERT_TRUE(sbvh::intersect_triangle(wr, a, b, c, kInf, t, u, v));
    EXPECT_EQ(t, 1.0f);
    // The hit point is (1 - u - v) a + u b + v c.
    const vec3 p = (1.0f - u - v) * a + u * b + v * c;
    EXPECT_NEAR(p.x, 0.0f, 1e-6f);
    EXPECT_NEAR(p.y, 0.0f, 1e-6f);
    EXPECT_TRUE(sbvh::intersect_triangle(wr, a, c, b, kInf, t, u, v));   // other winding
    EXPECT_FALSE(sbvh::intersect_triangle(wr, a, b, c, 1.0f, t, u, v));  // t == tmax
    const sbvh::WatertightRay later(sbvh::Ray{vec3(0.0f), vec3(0, 0, 1), 1.0f, kInf});
    EXPECT_FALSE(sbvh::intersect_triangle(later, a, b, c, kInf, t, u, v));  // t == tmin
    const sbvh::WatertightRay back(sbvh::Ray{vec3(0.0f), vec3(0, 0, -1), 0.0f, kInf});
    EXPECT_FALSE(sbvh::intersect_triangle(back, a, b, c, kInf, t, u, v));  // behind the origin
    // Degenerate triangles and edge-on views never hit.
    EXPECT_FALSE(sbvh::intersect_triangle(wr, a, a, a, kInf, t, u, v));
    EXPECT_FALSE(sbvh::intersect_triangle(wr, vec3(0, -1, 1), vec3(0, 1, 1), vec3(0, 0, 2), kInf, t, u, v));
}

vec3 inverse(const vec3& d) { return vec3(1.0f / d.x, 1.0f / d.y, 1.0f / d.z); }

TEST(Intersect, BoxWithZeroDirectionComponents) {
    const vec3 lo(0, 0, 0), hi(1, 1, 1);
    float te;
    // Straight through the middle, along z only.
    EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(0.5f, 0.5f, -1), inverse(vec3(0, 0, 1)), 0, kInf, te));
    EXPECT_NEAR(te, 1.0f, 1e-4f);
    EXPECT_FALSE(sbvh::intersect_box(lo, hi, vec3(1.5f, 0.5f, -1), inverse(vec3(0, 0, 1)), 0, kInf, te));
    EXPECT_FALSE(sbvh::intersect_box(lo, hi, vec3(0.5f, -0.5f, -1), inverse(vec3(0, 0, 1)), 0, kInf, te));
    // Negative zeros give -inf reciprocals.
    EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(0.5f, 0.5f, 2), inverse(vec3(-0.0f, -0.0f, -1)), 0, kInf, te));
    EXPECT_NEAR(te, 1.0f, 1e-4f);
    // Sliding along faces and edges (origin coordinate equal to a bound, zero direction):
    // the case where (lo - org) * inv = 0 * inf is NaN.
    for (float zero : {0.0f, -0.0f}) {
        EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(0, 0.5f, -1), inverse(vec3(zero, zero, 1)), 0, kInf, te));
        EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(1, 0.5f, -1), inverse(vec3(zero, zero, 1)), 0, kInf, te));
        EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(1, 1, -1), inverse(vec3(zero, zero, 1)), 0, kInf, te));
        EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(0, 0, 5), inverse(vec3(zero, zero, -1)), 0, kInf, te));
        EXPECT_NEAR(te, 4.0f, 1e-4f);
    }
    // A flat box (zero extent along z) crossed perpendicularly and with zero components.
    const vec3 flo(0, 0, 0.5f), fhi(1, 1, 0.5f);
    EXPECT_TRUE(sbvh::intersect_box(flo, fhi, vec3(0.5f, 0.5f, 0), inverse(vec3(0, 0, 1)), 0, kInf, te));
    EXPECT_NEAR(te, 0.5f, 1e-4f);
    EXPECT_TRUE(sbvh::intersect_box(flo, fhi, vec3(-1, 0.5f, 0.5f), inverse(vec3(1, 0, 0)), 0, kInf, te));
    EXPECT_FALSE(sbvh::intersect_box(flo, fhi, vec3(-1, 0.5f, 0.6f), inverse(vec3(1, 0, 0)), 0, kInf, te));
}

TEST(Intersect, BoxOriginOnFaceOrInside) {
    const vec3 lo(-1, -2, -3), hi(1, 2, 3);
    float te;
    // On a face, going in, going out, and moving within the face.
    EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(-1, 0, 0), inverse(vec3(1, 0.2f, 0.1f)), 0, kInf, te));
    EXPECT_EQ(te, 0.0f);
    EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(-1, 0, 0), inverse(vec3(-1, 0.2f, 0.1f)), 0, kInf, te));
    EXPECT_EQ(te, 0.0f);  // touches at t = 0
    EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(-1, 0, 0), inverse(vec3(0, 1, 1)), 0, kInf, te));
    // Inside: entry is tmin.
    EXPECT_TRUE(sbvh::intersect_box(lo, hi, vec3(0.2f, 0.3f, 0.4f), inverse(vec3(0.3f, -0.4f, 0.5f)), 0.25f, kInf, te));
    EXPECT_EQ(te, 0.25f);
    // Interval limits.
    EXPECT_FALSE(sbvh::intersect_box(lo, hi, vec3(-5, 0, 0), inverse(vec3(1, 0, 0)), 0, 3.0f, te));
    EXPECT_FALSE(sbvh::intersect_box(lo, hi, vec3(-5, 0, 0), inverse(vec3(1, 0, 0)), 7.0f, kInf, te));
    EXPECT_FALSE(sbvh::intersect_box(lo, hi, vec3(-5, 0, 0), inverse(vec3(-1, 0, 0)), 0, kInf, te));
    // Empty boxes are never hit, even by rays that would cross both planes.
    EXPECT_FALSE(sbvh::intersect_box(Bounds::empty().lo, Bounds::empty().hi, vec3(0.0f), inverse(vec3(1, 1, 1)), 0, kInf, te));
    EXPECT_FALSE(sbvh::intersect_box(vec3(1, 0, 0), vec3(-1, 1, 1), vec3(0, 0.5f, 0.5f), inverse(vec3(1, 0, 0)), 0, kInf, te));
}

// If the triangle test hits at t, the box around the triangle must hold t: queried with
// tmin = tmax = t, the box test has to say yes.
TEST(Intersect, BoxIsConservativeForItsTriangles) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f), pos(0.0f, 1.0f);
    int hits = 0;
    for (int i = 0; i < 200000; ++i) {
        const int kind = i % 5;
        const float scale = std::pow(10.0f, float(i % 7) * 3.0f - 9.0f);
        vec3 a(unit(rng), unit(rng), unit(rng)), b(unit(rng), unit(rng), unit(rng)), c(unit(rng), unit(rng), unit(rng));
        vec3 org(unit(rng), unit(rng), unit(rng));
        if (kind == 1 || kind == 2) {
            // A large axis-aligned floor with the origin near it: a flat box, and vertices
            // far away compared with the hit distance.
            const int axis = i % 3;
            const float plane = 0.1f * unit(rng);
            a *= 100.0f;
            b *= 100.0f;
            c *= 100.0f;
            a[axis] = b[axis] = c[axis] = plane;
            org[axis] = plane + 1e-3f * unit(rng);
        }
        a *= scale;
        b *= scale;
        c *= scale;
        org *= scale;
        const float s = std::sqrt(pos(rng)), r = pos(rng);
        const vec3 target = (1.0f - s) * a + s * (1.0f - r) * b + s * r * c;
        vec3 dir = kind == 3 ? vec3(unit(rng), unit(rng), unit(rng)) : target - org;
        if (kind == 4) dir[i % 3] = 0.0f;
        if (kind == 2) dir = glm::normalize(dir);
        const sbvh::Ray ray{org, dir, 0.0f, kInf};
        float t, u, v;
        if (!sbvh::intersect_triangle(sbvh::WatertightRay(ray), a, b, c, kInf, t, u, v)) continue;
        ++hits;
        Bounds bb = tri(a, b, c).bounds();
        float te;
        ASSERT_TRUE(sbvh::intersect_box(bb.lo, bb.hi, org, inverse(dir), t, t, te))
            << "case " << i << " t " << t;
    }
    EXPECT_GT(hits, 50000);
}

}  // namespace
