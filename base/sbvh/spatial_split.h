// Binned spatial split search along one axis (the body of the paper's loop (4)).
#pragma once

#include "core/build.h"
#include "reference.h"

#include <cstdint>
#include <limits>

namespace sbvh {

struct SpatialSplit {
    double cost = std::numeric_limits<double>::infinity();  // A(L) N(L) + A(R) N(R), estimated
    int axis = -1;
    float position = 0.0f;         // the plane x[axis] = position
    uint32_t left_count = 0;       // references entering bins left of the plane
    uint32_t right_count = 0;      // references leaving bins right of the plane
    Bounds left, right;            // boxes of the clipped references on each side
    bool valid() const { return axis >= 0; }
};

// Chops each reference into `bins` equal slabs of `bounds` along `axis` by clipping its
// triangle at every slab plane it crosses, then sweeps the planes between bins.
SpatialSplit find_spatial_split(const Reference* refs, uint32_t n, const Bounds& bounds, int axis,
                                int bins, const Triangle* triangles);

// The plane between bins i-1 and i of `bins` slabs over [lo, hi] (i = 0..bins).
float bin_plane(float lo, float hi, int bins, int i);

}  // namespace sbvh
