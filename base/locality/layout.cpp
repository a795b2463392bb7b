#include "locality/layout.h"

#include <cstdlib>

namespace locality {

LayoutMeasures measure_layout(const rt::GpuBvh& bvh) {
    LayoutMeasures m;
    m.inner_nodes = bvh.nodes.size();
    double distance = 0.0;
    uint64_t adjacent = 0, next_child = 0;
    for (size_t i = 0; i < bvh.nodes.size(); ++i) {
        const rt::GpuNode& n = bvh.nodes[i];
        const int64_t parent = int64_t(i);
        bool any_inner = false, next = false;
        for (const int32_t c : {n.child0, n.child1}) {
            if (c < 0) continue;  // a leaf: stored in GpuBvh::leaves, not among the nodes
            any_inner = true;
            ++m.inner_children;
            distance += double(std::llabs(int64_t(c) - parent));
            next = next || int64_t(c) == parent + 1;
        }
        if (n.child0 >= 0 && n.child1 >= 0) {
            ++m.inner_sibling_pairs;
            if (std::llabs(int64_t(n.child0) - int64_t(n.child1)) == 1) ++adjacent;
        }
        if (any_inner) {
            ++m.parents_of_inner;
            if (next) ++next_child;
        }
    }
    if (m.inner_children) m.mean_child_distance = distance / double(m.inner_children);
    if (m.inner_sibling_pairs) m.adjacent_siblings_share = double(adjacent) / double(m.inner_sibling_pairs);
    if (m.parents_of_inner) m.next_is_child_share = double(next_child) / double(m.parents_of_inner);
    return m;
}

}  // namespace locality
