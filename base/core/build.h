// The builder's interface: what every variant of base/sbvh implements and everything above
// it (commands, renderer, tests) calls. It lives here, outside the folder the patches touch,
// so that all code of one binary sees one definition of these types whatever its variant's
// patches change; each binary links exactly one implementation of build().
//
// The implementation is Spatial Split BVH construction (Stich et al. 2009) with the up-front
// reference pool of Ganestam & Doggett 2016: the paper's Algorithms 1-3 are
// base/sbvh/builder.cpp, object_split.cpp and spatial_split.cpp.
#pragma once

#include "core/tree.h"
#include "core/triangle.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace sbvh {

// Bins per axis the spatial split search supports (it keeps them on the stack).
constexpr int kMinSpatialBins = 2;
constexpr int kMaxSpatialBins = 256;

struct BuildParams {
    double traversal_cost = 1.0;     // Ct: cost of visiting an inner node
    double intersection_cost = 1.0;  // Ci: cost of one ray-triangle test
    int spatial_bins = 32;           // bins per axis for the spatial split search, in
                                     // [kMinSpatialBins, kMaxSpatialBins] (clamped)
    double alpha = 1e-5;             // try spatial splits when the object split's children
                                     // overlap by more than alpha * A(root)
    uint32_t min_leaf = 1;           // always a leaf at or below this many references
    uint32_t max_leaf = 8;           // never a leaf above this many (unless at max_depth)
    uint32_t max_depth = 64;         // nodes at this depth become leaves
    double slack = 0.5;              // extra reference room for spatial-split duplicates,
                                     // as a fraction of the triangle count
    int threads = 1;                 // thread count for the variants' num_threads() clauses;
                                     // unused by the serial base
    // Values of the builder's tunables (builder_tunables()) by name; one not named here takes
    // its default.
    std::map<std::string, int64_t> tunables;
};

// A knob of the code that a patch beyond the paper adds to the builder: it changes how the
// tree is built, never the tree. The paper's builder has none; a patch that adds one lists it
// in builder_tunables(), and `sbvh build` offers it as the option --<name>.
struct Tunable {
    const char* name;                // option name, e.g. "node-chunk"; JSON key "node_chunk"
    const char* help;
    int64_t default_value;
    int64_t min_value, max_value;
    const char* word = nullptr;      // a word the option takes for word_value, e.g. "auto"
    int64_t word_value = 0;
};

// The tunables of the builder this binary links, defined beside its build().
const std::vector<Tunable>& builder_tunables();

// The value of `t` in `params`: the one set there, else its default.
inline int64_t tunable_value(const BuildParams& params, const Tunable& t) {
    const auto it = params.tunables.find(t.name);
    return it == params.tunables.end() ? t.default_value : it->second;
}

struct BuildStats {
    uint64_t triangles = 0;          // input triangles
    uint64_t skipped_triangles = 0;  // non-finite input triangles left out of the tree
    uint64_t references = 0;         // references in leaves (triangles + duplicates)
    uint64_t reference_capacity = 0; // size of the up-front pool
    uint64_t slack_used = 0;         // duplicates, i.e. pool entries used beyond one per triangle
    uint64_t object_splits = 0;
    uint64_t spatial_splits = 0;
    uint64_t slack_fallbacks = 0;    // nodes that wanted a spatial split, had no room left and
                                     // took the object split (not those a leaf then beat)
    // The finished tree's measures: filled by measure_tree(), not by build(), so that a
    // timed build() is construction alone (a tree walk in the scattered node order of the
    // tasking variants costs them up to 3x the base's, and Embree's row is timed without it).
    TreeShape shape;
    double sah = 0.0;
};

// An upper bound on the bytes build() allocates for a soup of `triangles` triangles: its work
// arrays (sized from the count and params.slack) and the tree it returns at its largest; the
// soup itself is not counted, nor the small per-thread extras a patch may add (node chunks:
// 37 KB a thread at their default). The app layer checks it against the
// memory available before a build starts (app/memory_check.h): on Linux an allocation too
// large for the machine does not fail, the process is killed once it touches the pages.
uint64_t build_memory_bytes(uint64_t triangles, const BuildParams& params);

// Builds the tree over `triangles`. Deterministic: the same input and parameters give a
// bitwise identical tree (the serial base; parallel variants may renumber nodes).
Tree build(const TriangleSoup& triangles, const BuildParams& params, BuildStats* stats = nullptr);

// Fills stats' tree measures (shape, SAH with params' costs) from a finished tree.
inline void measure_tree(const Tree& tree, const BuildParams& params, BuildStats& stats) {
    stats.shape = tree_shape(tree);
    stats.sah = sah_cost(tree, params.traversal_cost, params.intersection_cost);
}

}  // namespace sbvh
