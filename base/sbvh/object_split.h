// Full-sweep SAH object split search along one axis (the body of the paper's loop (3)).
#pragma once

#include "reference.h"
#include "util/uninitialized_array.h"

#include <cstdint>
#include <limits>

namespace sbvh {

// A reference's position in one axis' centroid order: sort key and index into the node.
struct SortKey {
    uint32_t key;    // centroid as an order-preserving unsigned integer
    uint32_t index;  // position of the reference within the node's range
};

// One axis' private working memory. Each axis owns one, so the three searches of a node
// share no mutable state; a node uses only the slots of its own reference range.
// Left uninitialised, like the pool: a search writes every slot it reads.
struct AxisScratch {
    util::UninitializedArray<SortKey> keys, keys_tmp;  // sort buffers (the radix sort ping-pongs); the
                                                       // sweep keeps its suffix areas in the spare one
    util::UninitializedArray<Bounds> sorted;           // the references' boxes in sorted order
    void resize(size_t capacity) {
        keys.reset(capacity);
        keys_tmp.reset(capacity);
        sorted.reset(capacity);
    }
};

struct ObjectSplit {
    double cost = std::numeric_limits<double>::infinity();  // A(L) N(L) + A(R) N(R)
    int axis = -1;
    uint32_t left_count = 0;          // the first left_count references of `order` go left
    Bounds left, right;               // exact child boxes
    const SortKey* order = nullptr;   // the node's references sorted along `axis`
    bool valid() const { return axis >= 0; }
};

// Sorts the n references by centroid along `axis` in `scratch` (slots [0, n) of the
// pointers given) and sweeps every split position. Equal costs prefer the more balanced split,
// so that piles of identical references still halve.
ObjectSplit find_object_split(const Reference* refs, uint32_t n, int axis,
                              SortKey* keys, SortKey* keys_tmp, Bounds* sorted);

}  // namespace sbvh
