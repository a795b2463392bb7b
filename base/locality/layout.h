// Measures of how a flattened tree's inner nodes are laid out in memory, independent of any
// ray: how far a node's children sit from it and from each other. Node indices are those of
// rt::GpuBvh::nodes, the array the renderer reads.
#pragma once

#include "render/gpu_bvh.h"

#include <cstdint>

namespace locality {

struct LayoutMeasures {
    uint64_t inner_nodes = 0;
    uint64_t inner_children = 0;         // (parent, inner child) pairs
    double mean_child_distance = 0.0;    // mean |child - parent| over those pairs, in nodes
    uint64_t inner_sibling_pairs = 0;    // inner nodes whose two children are both inner
    double adjacent_siblings_share = 0.0;  // of those, the share with |child0 - child1| == 1
    uint64_t parents_of_inner = 0;       // inner nodes with at least one inner child
    double next_is_child_share = 0.0;    // of those, the share whose node parent + 1 is a child
                                         // (1.0 for a depth-first layout)
};

LayoutMeasures measure_layout(const rt::GpuBvh& bvh);

}  // namespace locality
