#include "locality/relayout.h"

#include "core/tree_walk.h"

#include <vector>

namespace locality {

sbvh::Tree relayout_depth_first(const sbvh::Tree& tree) {
    sbvh::Tree out;
    if (tree.nodes.empty()) {
        out.references = tree.references;
        return out;
    }
    // First pass: the new index of every reachable node is its pre-order rank.
    std::vector<uint32_t> order;
    order.reserve(tree.nodes.size());
    sbvh::walk_tree(tree, [&](uint32_t index, const sbvh::Node&, uint32_t) { order.push_back(index); });
    std::vector<uint32_t> renumbered(tree.nodes.size(), 0);
    for (uint32_t i = 0; i < order.size(); ++i) renumbered[order[i]] = i;

    out.nodes.resize(order.size());
    out.references.reserve(tree.references.size());
    for (uint32_t i = 0; i < order.size(); ++i) {
        const sbvh::Node& n = tree.nodes[order[i]];
        sbvh::Node& m = out.nodes[i];
        m = n;
        if (n.is_leaf()) {
            m.a = uint32_t(out.references.size());
            out.references.insert(out.references.end(), tree.references.begin() + n.a,
                                  tree.references.begin() + n.a + n.count);
        } else {
            m.a = renumbered[n.a];
            m.b = renumbered[n.b];
        }
    }
    return out;
}

}  // namespace locality
