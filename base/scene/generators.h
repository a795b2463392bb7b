// Procedural scenes: stand-ins for the paper's scenes and small stiff cases for the builder's
// numerics. Every generator is a pure function of (seed, target): the same arguments give
// bitwise the same triangles with any compiler and C++ library (mt19937_64, our own uniform
// mapping, and sin/cos from basic arithmetic only).
#pragma once

#include "core/triangle.h"

#include <cstdint>
#include <string>
#include <vector>

namespace scene {

// A target of 0 picks the kind's default size (default_triangles()).

// Many thin tubes swept along random smooth curves inside the unit sphere (NVIDIA Hairball).
// Scales from ~1k to millions of triangles; the count is within 12 of the target.
sbvh::TriangleSoup hairball(uint64_t seed, uint64_t target_triangles);

// An architectural hall: floor, walls and ceiling of long crossing slivers, two storeys of
// column rows with arches, transverse ribs, stairs, benches and curtains (Sponza, San Miguel).
// The count equals the target once the target exceeds the fixed structure (4,812 triangles).
sbvh::TriangleSoup interior(uint64_t seed, uint64_t target_triangles);

// Stiff cases, tens to a few thousand triangles each.
sbvh::TriangleSoup copies(uint64_t seed, uint64_t count);         // one triangle, many times
sbvh::TriangleSoup degenerate(uint64_t seed, uint64_t count);     // point, collinear and normal
sbvh::TriangleSoup coplanar(uint64_t seed, uint64_t count);       // every z == 0
sbvh::TriangleSoup huge(uint64_t seed, uint64_t count);           // |coordinates| ~ 1e30
sbvh::TriangleSoup tiny(uint64_t seed, uint64_t count);           // |coordinates| ~ 1e-30
sbvh::TriangleSoup far(uint64_t seed, uint64_t count);            // sphere r=500 at 1e7
sbvh::TriangleSoup far_collapsed(uint64_t seed, uint64_t count);  // sphere r=2 at 1e7
sbvh::TriangleSoup mixed_scales(uint64_t seed, uint64_t count);   // sizes 1e-6 .. 1e6
sbvh::TriangleSoup spanning(uint64_t seed, uint64_t count);       // diagonal slivers + small
sbvh::TriangleSoup single(uint64_t seed, uint64_t count);         // one triangle

// Every kind that generate() accepts, in a fixed order.
std::vector<std::string> generator_kinds();

// The size a target of 0 asks for.
uint64_t default_triangles(const std::string& kind);

// Dispatches on kind; throws std::invalid_argument listing the valid kinds for an unknown one.
sbvh::TriangleSoup generate(const std::string& kind, uint64_t seed, uint64_t target_triangles);

}  // namespace scene
