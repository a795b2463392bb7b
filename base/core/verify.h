// An independent check of a finished tree: it reads only the triangles and the tree (never
// the builder's state or statistics), so it can judge any variant's output or a dump file.
#pragma once

#include "core/tree.h"
#include "core/triangle.h"

#include <cstdint>
#include <string>
#include <vector>

namespace sbvh {

struct VerifyOptions {
    uint64_t seed = 1;             // all sampling is deterministic in the seed
    int rays = 2000;               // random rays compared against brute force (capped, see below)
    int samples_per_triangle = 8;  // random interior points per triangle, besides its vertices,
                                   // edge midpoints and centroid
    double traversal_cost = 1, intersection_cost = 1;  // for the SAH comparison
};

struct VerifyReport {
    bool ok = true;                   // error_count == 0
    std::vector<std::string> errors;  // the first kMaxErrors messages
    uint64_t error_count = 0;

    // The tree as the verifier saw it (reachable part).
    uint64_t triangles = 0;          // input triangles
    uint64_t skipped_triangles = 0;  // non-finite ones, which the tree may leave out
    uint64_t nodes = 0, leaves = 0, references = 0, depth = 0;
    double sah = 0;       // recomputed by the verifier's own loop
    double tree_sah = 0;  // sbvh::sah_cost, which has to agree with it

    // How much the sampling checks covered. rays_checked is below VerifyOptions::rays when
    // rays * triangles would exceed kMaxBruteForceTests.
    uint64_t rays_checked = 0, rays_hit = 0, points_checked = 0;
    // Hits of (g) that the triangle test reported off their triangle, which neither side
    // counts: slivers and edge-on triangles, outside that test's guarantee.
    uint64_t hits_off_triangle = 0;

    static constexpr size_t kMaxErrors = 20;
    static constexpr double kMaxBruteForceTests = 2e8;
};

// Checks, in order (each error message names the node or triangle at fault):
//  (a) structure: indices in range, every node reached exactly once from the root, inner
//      children distinct, leaf ranges inside the reference array;
//  (b) boxes: no NaN, every child box inside its parent's;
//  (c) references: ids in range, no triangle twice in one leaf, every finite triangle
//      referenced somewhere;
//  (d) coverage: vertices, edge midpoints, centroid and random points of each triangle lie
//      (exactly, in double) inside some leaf box that references it;
//  (e) counts: leaf counts add up to the reference array, each slot in one leaf,
//      nodes == 2 * leaves - 1;
//  (f) SAH: recomputed here and compared with sbvh::sah_cost (relative 1e-9);
//  (g) rays: closest hits through the tree (core/intersect.h) equal brute force, bit for
//      bit in t, both counting only hits that lie on their triangle (within the traversal's
//      margin, in double); a quarter of the rays each go anywhere, at random interior points,
//      at interior points along an axis, and at vertices or edge midpoints. Scenes far from
//      unit scale are checked scaled by a power of two (exact) so the float test can hit.
// (f) and (g) need a sound structure and are skipped when (a) fails.
VerifyReport verify_tree(const TriangleSoup& triangles, const Tree& tree,
                         const VerifyOptions& options = {});

// "OK: 12345 nodes, 678 leaves, SAH 31.2, 2000 rays, 123456 points", or "FAILED: ..."
// followed by the recorded errors, one per line.
std::string format_summary(const VerifyReport& report);

}  // namespace sbvh
