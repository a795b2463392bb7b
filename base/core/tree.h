// The built hierarchy: node layout shared by the builder, the dump format, the verifier and
// the renderer, plus the SAH cost of a finished tree. See docs/tree-format.md.
#pragma once

#include "core/bounds.h"
#include "core/triangle.h"

#include <cstdint>
#include <string>
#include <vector>

namespace sbvh {

// count == 0: inner node with children a and b.
// count  > 0: leaf holding Tree::references[a, a + count).
struct Node {
    Bounds box;
    uint32_t a = 0;
    uint32_t b = 0;
    uint32_t count = 0;

    bool is_leaf() const { return count > 0; }
};

struct Tree {
    std::vector<Node> nodes;            // node 0 is the root
    std::vector<uint32_t> references;   // triangle ids, leaves index into this
};

// (Ct * sum_inner A(n) + Ci * sum_leaves N(l) A(l)) / A(root); the root counts as inner
// unless it is a leaf. Returns 0 for an empty tree or a root of zero area. Like tree_shape,
// throws std::runtime_error for a malformed tree (see walk_tree in core/tree_walk.h).
double sah_cost(const Tree& tree, double traversal_cost = 1.0, double intersection_cost = 1.0);

// Shape statistics computed from the finished tree alone.
struct TreeShape {
    uint32_t nodes = 0, leaves = 0, depth = 0, largest_leaf = 0;
    uint64_t references = 0;
};
TreeShape tree_shape(const Tree& tree);

}  // namespace sbvh
