// Chunks of a node's reference range, for split searches whose results combine exactly.
//
// Each split search can run over consecutive chunks of the node's references and combine the
// chunks' results in chunk order: counts add, and boxes grow by min and max, which pick the
// same float (signed zeros included) however a sequence is grouped, so the result is bit for
// bit the one of a single chunk. The base searches every node as one chunk;
// patches/future-parallel-top.patch runs the chunks of large nodes as tasks.
#pragma once

#include <cstdint>

namespace sbvh {

// Chunk c of `chunks` over [0, n) is [chunk_begin(n, chunks, c), chunk_begin(n, chunks, c + 1));
// with more chunks than references some are empty.
inline uint32_t chunk_begin(uint32_t n, uint32_t chunks, uint32_t c) {
    return uint32_t(uint64_t(n) * c / chunks);
}

// Runs body(c) for every chunk c. The bodies of different chunks write disjoint data.
template <typename Body>
void for_each_chunk(uint32_t chunks, const Body& body) {
    if (chunks == 1) {
        body(0u);
        return;
    }
    // PATCHES: future-parallel-top makes each chunk a task.
    for (uint32_t c = 0; c < chunks; ++c) body(c);
}

}  // namespace sbvh
