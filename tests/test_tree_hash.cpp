// The tree fingerprints and the validating walk of core/: what the hashes may and may not
// see, and that no walk over a malformed tree reads out of range or runs forever.
#include "core/build.h"
#include "core/tree.h"
#include "core/tree_hash.h"
#include "core/tree_walk.h"
#include "scene/generators.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using namespace sbvh;

namespace {

Tree built_tree() {
    BuildParams params;
    return build(scene::hairball(3, 2000), params);
}

uint32_t some_inner_node(const Tree& tree, uint32_t skip = 0) {
    for (uint32_t i = 0; i < tree.nodes.size(); ++i)
        if (!tree.nodes[i].is_leaf() && skip-- == 0) return i;
    ADD_FAILURE() << "no inner node";
    return 0;
}

// The same tree with its nodes stored in another order: node i moves to slot perm[i], the
// root stays in slot 0, and children are renamed to match.
Tree renumbered(const Tree& tree, uint64_t seed) {
    std::vector<uint32_t> perm(tree.nodes.size());
    std::iota(perm.begin(), perm.end(), 0u);
    std::mt19937_64 rng(seed);
    std::shuffle(perm.begin() + 1, perm.end(), rng);
    Tree out;
    out.references = tree.references;
    out.nodes.resize(tree.nodes.size());
    for (uint32_t i = 0; i < tree.nodes.size(); ++i) {
        Node n = tree.nodes[i];
        if (!n.is_leaf()) {
            n.a = perm[n.a];
            n.b = perm[n.b];
        }
        out.nodes[perm[i]] = n;
    }
    return out;
}

std::string error_of(const Tree& tree) {
    try {
        walk_tree(tree, [](uint32_t, const Node&, uint32_t) {});
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(TreeHash, SwappingTwoChildrenKeepsTheStructureAndChangesTheOrder) {
    const Tree tree = built_tree();
    for (uint32_t k = 0; k < 3; ++k) {
        Tree swapped = tree;
        Node& n = swapped.nodes[some_inner_node(swapped, 50 * k)];
        std::swap(n.a, n.b);
        EXPECT_EQ(tree_structure_hash(swapped), tree_structure_hash(tree)) << k;
        EXPECT_NE(tree_order_hash(swapped), tree_order_hash(tree)) << k;
    }
}

TEST(TreeHash, RenumberingNodesKeepsTheStructureAndChangesTheOrder) {
    const Tree tree = built_tree();
    const Tree other = renumbered(tree, 11);
    EXPECT_EQ(tree_structure_hash(other), tree_structure_hash(tree));
    EXPECT_NE(tree_order_hash(other), tree_order_hash(tree));
    EXPECT_EQ(sah_cost(other), sah_cost(tree));
    EXPECT_EQ(tree_shape(other).depth, tree_shape(tree).depth);
}

TEST(TreeHash, AnyChangeOfTheTreeChangesBothHashes) {
    const Tree tree = built_tree();
    const auto differs = [&](const Tree& t, const char* what) {
        EXPECT_NE(tree_structure_hash(t), tree_structure_hash(tree)) << what;
        EXPECT_NE(tree_order_hash(t), tree_order_hash(tree)) << what;
    };
    Tree box = tree;
    float& hi = box.nodes[some_inner_node(box, 7)].box.hi.x;
    hi = std::nextafter(hi, 1e30f);
    differs(box, "one box bound one ulp wider");
    Tree ref = tree;
    for (const Node& n : ref.nodes)
        if (n.is_leaf()) {
            ref.references[n.a] ^= 1u;
            break;
        }
    differs(ref, "one triangle id");
    Tree moved = tree;  // two leaves trade one reference each, counts kept
    std::vector<uint32_t> leaves;
    for (uint32_t i = 0; i < moved.nodes.size(); ++i)
        if (moved.nodes[i].is_leaf()) leaves.push_back(i);
    ASSERT_GE(leaves.size(), 2u);
    uint32_t& r0 = moved.references[moved.nodes[leaves.front()].a];
    uint32_t& r1 = moved.references[moved.nodes[leaves.back()].a];
    ASSERT_NE(r0, r1);
    std::swap(r0, r1);
    differs(moved, "two references swapped between leaves");
}

TEST(TreeHash, EmptyAndSingleLeafTrees) {
    EXPECT_EQ(tree_structure_hash(Tree{}), 0u);
    Tree leaf;
    leaf.nodes = {Node{Bounds{Vec3(0), Vec3(1)}, 0, 0, 2}};
    leaf.references = {0, 1};
    Tree other = leaf;
    other.references = {1, 0};
    EXPECT_NE(tree_structure_hash(leaf), tree_structure_hash(other));  // a leaf's order is its content
}

TEST(TreeWalk, PreOrderChildAFirstWithDepths) {
    // 0 -> (1, 2), 2 -> (3, 4)
    Tree t;
    const Bounds b{Vec3(0), Vec3(1)};
    t.nodes = {Node{b, 1, 2, 0}, Node{b, 0, 0, 1}, Node{b, 3, 4, 0}, Node{b, 1, 0, 1}, Node{b, 2, 0, 1}};
    t.references = {0, 1, 2};
    std::vector<std::pair<uint32_t, uint32_t>> seen;
    walk_tree(t, [&](uint32_t i, const Node&, uint32_t depth) { seen.push_back({i, depth}); });
    const std::vector<std::pair<uint32_t, uint32_t>> expected = {{0, 1}, {1, 2}, {2, 2}, {3, 3}, {4, 3}};
    EXPECT_EQ(seen, expected);
}

TEST(TreeWalk, MalformedTreesThrowNamingTheNode) {
    const Bounds b{Vec3(0), Vec3(1)};
    Tree t;
    t.nodes = {Node{b, 1, 2, 0}, Node{b, 0, 0, 1}, Node{b, 1, 0, 1}};
    t.references = {0, 1};
    EXPECT_EQ(error_of(t), "");

    Tree cycle = t;
    cycle.nodes[2] = Node{b, 3, 0, 0};  // child b back to the root
    cycle.nodes.push_back(Node{b, 0, 0, 1});
    EXPECT_NE(error_of(cycle).find("node 2 reaches node 0 a second time"), std::string::npos) << error_of(cycle);
    EXPECT_THROW(tree_shape(cycle), std::runtime_error);
    EXPECT_THROW(sah_cost(cycle), std::runtime_error);
    EXPECT_THROW(tree_structure_hash(cycle), std::runtime_error);

    Tree shared = t;
    shared.nodes[0].b = 1;  // both children are node 1
    EXPECT_NE(error_of(shared).find("node 0 reaches node 1 a second time"), std::string::npos) << error_of(shared);

    Tree range = t;
    range.nodes[0].a = 1000;
    EXPECT_NE(error_of(range).find("node 0 has child 1000, beyond its 3 nodes"), std::string::npos) << error_of(range);
    EXPECT_THROW(tree_structure_hash(range), std::runtime_error);

    Tree leaf = t;
    leaf.nodes[2].count = 5;  // references [1, 6) of 2
    EXPECT_NE(error_of(leaf).find("leaf node 2 holds references [1, 6), beyond the 2 references"), std::string::npos)
        << error_of(leaf);
}

TEST(TreeWalk, DeepTreeNeedsNoRecursion) {
    // A 200000-deep caterpillar: inner node 2i has leaf 2i + 1 and next node 2i + 2.
    const uint32_t depth = 200000;
    const Bounds b{Vec3(0), Vec3(1)};
    Tree tree;
    for (uint32_t i = 0; i + 1 < depth; ++i) {
        tree.nodes.push_back(Node{b, 2 * i + 1, 2 * i + 2, 0});
        tree.nodes.push_back(Node{b, i, 0, 1});
    }
    tree.nodes.push_back(Node{b, depth - 1, 0, 1});
    tree.references.resize(depth, 0);
    uint32_t deepest = 0, visited = 0;
    walk_tree(tree, [&](uint32_t, const Node&, uint32_t d) {
        deepest = std::max(deepest, d);
        ++visited;
    });
    EXPECT_EQ(deepest, depth);
    EXPECT_EQ(visited, 2 * depth - 1);
    (void)tree_structure_hash(tree);
}
