#include "core/tree_hash.h"

#include "core/tree_walk.h"
#include "util/hash.h"

#include <algorithm>
#include <cstring>
#include <vector>

namespace sbvh {
namespace {

// Order-sensitive combination of the running hash with one more value.
uint64_t mix(uint64_t h, uint64_t v) {
    h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    return util::splitmix64_mix(h);
}

uint64_t hash_box(uint64_t h, const Bounds& b) {
    uint32_t bits[6];
    std::memcpy(bits, &b.lo, 12);
    std::memcpy(bits + 3, &b.hi, 12);
    for (uint32_t v : bits) h = mix(h, v);
    return h;
}

}  // namespace

uint64_t tree_structure_hash(const Tree& tree) {
    if (tree.nodes.empty()) return 0;
    // Reverse pre-order visits every node after its children, so each inner node's hash
    // combines finished ones.
    std::vector<uint32_t> preorder;
    preorder.reserve(tree.nodes.size());
    walk_tree(tree, [&](uint32_t index, const Node&, uint32_t) { preorder.push_back(index); });
    std::vector<uint64_t> hash(tree.nodes.size(), 0);
    for (auto it = preorder.rbegin(); it != preorder.rend(); ++it) {
        const Node& n = tree.nodes[*it];
        if (n.is_leaf()) {
            uint64_t h = hash_box(mix(1, n.count), n.box);
            for (uint32_t k = 0; k < n.count; ++k) h = mix(h, tree.references[n.a + k]);
            hash[*it] = h;
        } else {
            const uint64_t lo = std::min(hash[n.a], hash[n.b]), hi = std::max(hash[n.a], hash[n.b]);
            hash[*it] = mix(mix(hash_box(2, n.box), lo), hi);
        }
    }
    return hash[0];
}

uint64_t tree_order_hash(const Tree& tree) {
    uint64_t h = mix(3, tree.nodes.size());
    for (const Node& n : tree.nodes) h = mix(mix(mix(hash_box(h, n.box), n.a), n.b), n.count);
    for (uint32_t r : tree.references) h = mix(h, r);
    return h;
}

}  // namespace sbvh
