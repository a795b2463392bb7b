// Full-sweep SAH object split search along one axis (the body of the paper's loop (3)).
#pragma once

#include "reference.h"

#include <cstdint>
#include <limits>
#include <vector>

namespace sbvh {

// A reference's position in one axis' centroid order: sort key and index into the node.
struct SortKey {
    uint32_t key;    // centroid as an order-preserving unsigned integer
    uint32_t index;  // position of the reference within the node's range
};

// One axis' private working memory. Each axis owns one, so the three searches of a node
// share no mutable state; a node uses only the slots of its own reference range.
struct AxisScratch {
    std::vector<SortKey> keys, keys_tmp;  // sort buffers (radix sort ping-pongs between them)
    std::vector<Bounds> suffix;           // boxes of references [i, n) in sorted order
    void resize(size_t capacity) {
        keys.resize(capacity);
        keys_tmp.resize(capacity);
        suffix.resize(capacity);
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
// so that piles of identical references still halve. Every step runs over `chunks` chunks of
// the range (chunks.h) and returns the same split and order, bit for bit, for any count.
ObjectSplit find_object_split(const Reference* refs, uint32_t n, int axis,
                              SortKey* keys, SortKey* keys_tmp, Bounds* suffix, uint32_t chunks = 1);

}  // namespace sbvh
