// A reference is one triangle's presence in the hierarchy: its id and a box bounding the
// part of it that this reference covers. Spatial splits cut references in two.
#pragma once

#include "core/bounds.h"
#include "core/triangle.h"

#include <cstdint>

namespace sbvh {

struct Reference {
    Bounds box;
    uint32_t triangle = 0;
};

// Clips the triangle (restricted to `box`, the part this reference covers) against the plane
// x[axis] = plane and returns the boxes of the parts on each side. Each result is
// conservative: it contains every point of the triangle inside `box` on its side, and never
// leaves `box`. A side the triangle does not reach comes back empty.
void split_reference(const Triangle& triangle, const Bounds& box, int axis, float plane,
                     Bounds& left, Bounds& right);

}  // namespace sbvh

namespace sbvh {

// Chops a reference into the slabs [planes[i], planes[i + 1]] for i = first..last along
// `axis` and grows slab_boxes[i] by the box of the triangle's part in that slab (clipped to
// `box`, conservative like split_reference). planes must be non-decreasing.
void chop_reference(const Triangle& triangle, const Bounds& box, int axis, const float* planes,
                    int first, int last, Bounds* slab_boxes);

}  // namespace sbvh
