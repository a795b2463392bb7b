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

// The loop over several chunks, kept out of line: clang compiles a function that holds an
// OpenMP construct to ask the runtime for its thread on every call, so while this loop sat
// inline in the searches, every one-chunk search of an OpenMP build paid for it (callgrind on
// interior-100k: a runtime call on each of find_object_split's 324k calls).
template <typename Body>
[[gnu::noinline]] void for_each_of_several_chunks(uint32_t chunks, const Body& body) {
    // PATCHES: future-parallel-top makes each chunk a task.
    for (uint32_t c = 0; c < chunks; ++c) body(c);
}

// Runs body(c) for every chunk c. The bodies of different chunks write disjoint data.
template <typename Body>
void for_each_chunk(uint32_t chunks, const Body& body) {
    if (chunks == 1) return body(0u);
    for_each_of_several_chunks(chunks, body);
}

}  // namespace sbvh
