#include "render/gpu_bvh.h"

#include "core/tree_walk.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace rt {
namespace {

// Child `side` (0 or 1) of a node gets box b x 2^e.
void set_box(GpuNode& n, int side, const sbvh::Bounds& b, int e) {
    for (int k = 0; k < 3; ++k) {
        n.lo[3 * side + k] = std::ldexp(b.lo[k], e);
        n.hi[3 * side + k] = std::ldexp(b.hi[k], e);
    }
}

void copy_vertex(float dst[3], const sbvh::Vec3& v, int e) {
    for (int k = 0; k < 3; ++k) dst[k] = std::ldexp(v[k], e);
}

}  // namespace

sbvh::Bounds scene_bounds(const sbvh::TriangleSoup& soup) {
    sbvh::Bounds b;
    for (const sbvh::Triangle& t : soup)
        if (t.is_finite()) b.grow(t.bounds());
    return b;
}

GpuBvh make_gpu_bvh(const sbvh::Tree& tree, const sbvh::TriangleSoup& soup, int scale_exp) {
    GpuBvh out;
    const auto fail = [](const std::string& what) {
        throw std::runtime_error("render: invalid tree: " + what);
    };

    // A leaf range copied into the triangle array; returns the child code ~leaf.
    const auto add_leaf = [&](const sbvh::Node& n, uint32_t index) -> int32_t {
        if (uint64_t(n.a) + n.count > tree.references.size())
            fail("leaf " + std::to_string(index) + " references past the end");
        GpuLeaf leaf{uint32_t(out.triangles.size()), n.count};
        for (uint32_t i = 0; i < n.count; ++i) {
            const uint32_t id = tree.references[n.a + i];
            if (id >= soup.size()) fail("leaf " + std::to_string(index) + " names triangle " + std::to_string(id));
            GpuTriangle t{};
            copy_vertex(t.v0, soup[id].v[0], scale_exp);
            copy_vertex(t.v1, soup[id].v[1], scale_exp);
            copy_vertex(t.v2, soup[id].v[2], scale_exp);
            t.id = id;
            out.triangles.push_back(t);
        }
        out.leaves.push_back(leaf);
        return ~int32_t(out.leaves.size() - 1);
    };

    if (tree.nodes.empty() || tree.references.empty()) {
        // Nothing to hit: a root whose two (zero-size) children hold no triangles.
        GpuNode root{};
        out.leaves.push_back({0, 0});
        root.child0 = root.child1 = ~0;
        out.nodes.push_back(root);
        out.depth = 1;
        return out;
    }
    if (tree.nodes.size() > uint64_t(INT32_MAX) || tree.references.size() > uint64_t(INT32_MAX))
        fail("too large for 32-bit child codes");

    const sbvh::Node& root = tree.nodes[0];
    if (root.is_leaf()) {
        // The kernel's loop starts at an inner node: give the leaf an empty sibling.
        GpuNode g{};
        set_box(g, 0, root.box, scale_exp);
        set_box(g, 1, root.box, scale_exp);
        g.child0 = add_leaf(root, 0);
        out.leaves.push_back({0, 0});
        g.child1 = ~int32_t(out.leaves.size() - 1);
        out.nodes.push_back(g);
        out.depth = 1;
        return out;
    }

    // Builder order: inner node i goes to the slot given by its rank among the inner nodes in
    // index order, and triangles follow the tree's reference array. The renderer therefore sees
    // exactly the memory layout the builder produced, so the node-order effects of the
    // parallel variants (paper, section 6 and figure 9) show up in render times instead of
    // being normalised away by a re-layout.
    std::vector<int32_t> code(tree.nodes.size(), 0);
    int32_t inner_nodes = 0;
    for (uint32_t i = 0; i < tree.nodes.size(); ++i)
        if (!tree.nodes[i].is_leaf()) code[i] = inner_nodes++;
    for (uint32_t i = 0; i < tree.nodes.size(); ++i)
        if (tree.nodes[i].is_leaf()) code[i] = add_leaf(tree.nodes[i], i);
    out.nodes.resize(size_t(inner_nodes));

    try {
        sbvh::walk_tree(tree, [&](uint32_t index, const sbvh::Node& n, uint32_t depth) {
            if (n.is_leaf()) return;
            out.depth = std::max(out.depth, depth);
            GpuNode& g = out.nodes[size_t(code[index])];
            set_box(g, 0, tree.nodes[n.a].box, scale_exp);
            set_box(g, 1, tree.nodes[n.b].box, scale_exp);
            g.child0 = code[n.a];
            g.child1 = code[n.b];
        });
    } catch (const std::runtime_error& e) {
        fail(e.what());
    }
    return out;
}

}  // namespace rt
