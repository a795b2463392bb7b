// Two fingerprints of a tree. The structural hash ignores node numbering (children are an
// unordered pair), so it is equal for every variant, thread count and compiler when they
// build the same tree; the order hash covers the node array and the reference array as
// stored, so it shows the node-order nondeterminism of the parallel recursion (paper,
// section 6). Reports print them with util::hex64.
#pragma once

#include "core/tree.h"

#include <cstdint>

namespace sbvh {

// Throws std::runtime_error for a malformed tree (see walk_tree).
uint64_t tree_structure_hash(const Tree& tree);
uint64_t tree_order_hash(const Tree& tree);

}  // namespace sbvh
