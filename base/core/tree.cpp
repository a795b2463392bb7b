// SAH cost and shape of a finished tree, both over walk_tree (which throws on a malformed
// tree; sbvh::verify_tree is the function that reports such trees).
#include "core/tree.h"

#include "core/tree_walk.h"

#include <algorithm>

namespace sbvh {

double sah_cost(const Tree& tree, double traversal_cost, double intersection_cost) {
    if (tree.nodes.empty()) return 0.0;
    const double root_area = tree.nodes[0].box.area();
    if (root_area == 0.0) return 0.0;
    double inner = 0.0, leaves = 0.0;
    walk_tree(tree, [&](uint32_t, const Node& node, uint32_t) {
        if (node.is_leaf())
            leaves += double(node.count) * node.box.area();
        else
            inner += node.box.area();
    });
    return (traversal_cost * inner + intersection_cost * leaves) / root_area;
}

// depth = number of nodes on the longest root-to-leaf path: 1 for a single leaf.
TreeShape tree_shape(const Tree& tree) {
    TreeShape shape;
    walk_tree(tree, [&](uint32_t, const Node& node, uint32_t depth) {
        ++shape.nodes;
        shape.depth = std::max(shape.depth, depth);
        if (!node.is_leaf()) return;
        ++shape.leaves;
        shape.largest_leaf = std::max(shape.largest_leaf, node.count);
        shape.references += node.count;
    });
    return shape;
}

}  // namespace sbvh
