// The one walk over a tree that everything but the verifier uses (SAH, shape, hashes, the
// renderer's flattening). It validates as it goes, so no caller can read out of range or loop
// forever on a malformed tree; the verifier keeps its own independent walk, which reports
// every fault instead of stopping at the first.
#pragma once

#include "core/tree.h"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sbvh {

// Calls visit(index, node, depth) for every node reachable from the root, in depth-first
// pre-order with child a before child b, the root at depth 1. Throws std::runtime_error
// naming the nodes when a leaf's reference range runs past Tree::references, or an inner
// node has a child index out of range or reaches a node that was already reached (a cycle
// or a shared subtree). A node's children are checked before it is visited, so the visitor
// may read tree.nodes[node.a] and tree.nodes[node.b]. Iterative, so deep trees cannot
// overflow the call stack. An empty tree visits nothing.
template <typename Visit>
void walk_tree(const Tree& tree, Visit&& visit) {
    const size_t n = tree.nodes.size();
    if (n == 0) return;
    std::vector<uint8_t> reached(n, 0);
    std::vector<std::pair<uint32_t, uint32_t>> stack{{0u, 1u}};  // (node, depth)
    reached[0] = 1;
    while (!stack.empty()) {
        const auto [index, depth] = stack.back();
        stack.pop_back();
        const Node& node = tree.nodes[index];
        if (node.is_leaf()) {
            if (uint64_t(node.a) + node.count > tree.references.size())
                throw std::runtime_error("tree: leaf node " + std::to_string(index) + " holds references [" +
                                         std::to_string(node.a) + ", " + std::to_string(uint64_t(node.a) + node.count) +
                                         "), beyond the " + std::to_string(tree.references.size()) + " references");
            visit(index, node, depth);
            continue;
        }
        // Children are checked before the node is visited, so a visitor may look at them.
        for (const uint32_t child : {node.b, node.a}) {
            if (child >= n)
                throw std::runtime_error("tree: node " + std::to_string(index) + " has child " +
                                         std::to_string(child) + ", beyond its " + std::to_string(n) + " nodes");
            if (reached[child])
                throw std::runtime_error("tree: node " + std::to_string(index) + " reaches node " +
                                         std::to_string(child) + " a second time (a cycle or a shared subtree)");
            reached[child] = 1;
        }
        visit(index, node, depth);
        stack.push_back({node.b, depth + 1});  // b first: a is visited first
        stack.push_back({node.a, depth + 1});
    }
}

}  // namespace sbvh
