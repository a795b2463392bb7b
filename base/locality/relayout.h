// Renumbering a finished tree without changing it: the causal test of the paper's claim that
// the tasking variants' node order costs render time (section 6). Rendering every variant's
// tree both as built and relaid out separates the effect of the order from everything else.
#pragma once

#include "core/tree.h"

namespace locality {

// The same tree with its nodes numbered in depth-first pre-order (a node, then child a's
// subtree, then child b's) and the references stored in the order of the leaves so visited.
// Children keep their a/b roles, so tree_structure_hash is unchanged and a renderer visits
// the same nodes and triangles in the same order. Deterministic: trees of one structure and
// one a/b assignment come out identical whatever order they were built in. Throws
// std::runtime_error for a malformed tree (see sbvh::walk_tree).
sbvh::Tree relayout_depth_first(const sbvh::Tree& tree);

}  // namespace locality
