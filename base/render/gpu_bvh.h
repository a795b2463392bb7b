// The sbvh::Tree flattened for the renderer: 2-wide nodes that hold both children's boxes
// (one fetch decides which children a ray enters), inner nodes in the builder's own order (so a
// variant's node order reaches the renderer unchanged), and
// triangle vertices copied in leaf order so that a leaf reads one contiguous range.
// The same arrays feed the OpenCL kernel (kernels/ao.cl) and the CPU reference.
#pragma once

#include "core/bounds.h"
#include "core/tree.h"
#include "core/triangle.h"

#include <cstdint>
#include <vector>

namespace rt {

// Two float8 in the kernel, so that one vector operation handles an axis bound of both
// children: (lo0.xyz, lo1.xyz, child0, child1), (hi0.xyz, hi1.xyz, -, -).
// child >= 0: index of an inner node; child < 0: leaf ~child in GpuBvh::leaves.
struct GpuNode {
    float lo[6];  // child 0's lower corner, then child 1's
    int32_t child0;
    int32_t child1;
    float hi[6];  // child 0's upper corner, then child 1's
    int32_t pad0;
    int32_t pad1;
};
static_assert(sizeof(GpuNode) == 64, "GpuNode must match the kernel's 2 x float8");

// Triangles [first, first + count) of GpuBvh::triangles; count may be 0 (empty child).
struct GpuLeaf {
    uint32_t first;
    uint32_t count;
};
static_assert(sizeof(GpuLeaf) == 8, "GpuLeaf must match the kernel's uint2");

// Three float4 in the kernel; `id` is the input triangle index, the primary ray's
// tie-break, so that duplicates made by spatial splits report the same triangle.
struct GpuTriangle {
    float v0[3];
    uint32_t id;
    float v1[3];
    uint32_t pad0;
    float v2[3];
    uint32_t pad1;
};
static_assert(sizeof(GpuTriangle) == 48, "GpuTriangle must match the kernel's 3 x float4");

struct GpuBvh {
    std::vector<GpuNode> nodes;  // at least one; node 0 is the root
    std::vector<GpuLeaf> leaves;
    std::vector<GpuTriangle> triangles;
    uint32_t depth = 0;          // inner-node levels; a traversal stack of depth + 1 suffices
};

// Flattens `tree` built over `soup`, every box corner and vertex multiplied by 2^scale_exp
// (exact; render/framing.h says why and by how much). Throws std::runtime_error when the tree
// is not a valid tree over the soup (index out of range, a node reached twice, empty inner
// child). An empty tree becomes a root with two empty leaves.
GpuBvh make_gpu_bvh(const sbvh::Tree& tree, const sbvh::TriangleSoup& soup, int scale_exp = 0);

// Bounds of the finite triangles (the ones the builder keeps).
sbvh::Bounds scene_bounds(const sbvh::TriangleSoup& soup);

}  // namespace rt
