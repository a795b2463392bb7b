#include "spatial_split.h"

#include <algorithm>
#include <cmath>
#include <new>

namespace sbvh {
namespace {

// Stack storage for per-bin data: only the first `bins` entries are constructed, so a small
// node does not pay for clearing kMaxSpatialBins boxes on every axis.
template <typename T>
struct BinArray {
    union {
        T v[kMaxSpatialBins];
    };
    explicit BinArray(int n, const T& init = T()) {
        for (int i = 0; i < n; ++i) new (&v[i]) T(init);
    }
    T& operator[](int i) { return v[i]; }
    T* data() { return v; }
};

// The bin of `bins` over [lo, lo + bins / scale) that holds x (ends clamped). Truncation of
// the clamped value is its floor: no call to floor (which clang makes), and no branch.
int bin_of(float x, float lo, double scale, int bins) {
    const double t = (double(x) - double(lo)) * scale;
    return int(std::clamp(t, 0.0, double(bins - 1)));
}

// Chops the n references into the bins between the planes plane[0..bins]: grows box[i] by
// each one's part in bin i and counts it in entries[] of its first bin and exits[] of its last.
void bin_references(const Reference* refs, uint32_t n, const Triangle* triangles, int axis, const float* plane,
                    int bins, double scale, Bounds* box, uint32_t* entries, uint32_t* exits) {
    const float lo = plane[0];
    for (uint32_t r = 0; r < n; ++r) {
        const Reference& ref = refs[r];
        const int first = bin_of(ref.box.lo[axis], lo, scale, bins);
        const int last = std::max(first, bin_of(ref.box.hi[axis], lo, scale, bins));
        if (first == last) box[first].grow(ref.box);
        else chop_reference(triangles[ref.triangle], ref.box, axis, plane, first, last, box);
        ++entries[first];
        ++exits[last];
    }
}

}  // namespace

float bin_plane(float lo, float hi, int bins, int i) {
    if (i <= 0) return lo;
    if (i >= bins) return hi;
    return float(double(lo) + (double(hi) - double(lo)) * double(i) / double(bins));
}

SpatialSplit find_spatial_split(const Reference* refs, uint32_t n, const Bounds& bounds, int axis,
                                int bins, const Triangle* triangles) {
    SpatialSplit best;
    bins = std::clamp(bins, kMinSpatialBins, kMaxSpatialBins);
    const float lo = bounds.lo[axis], hi = bounds.hi[axis];
    if (n < 2 || !(hi > lo)) return best;

    BinArray<Bounds> bin_box(bins), right_box(bins);
    BinArray<uint32_t> entries(bins, 0), exits(bins, 0), right_count(bins, 0);
    float plane[kMaxSpatialBins + 1];
    for (int i = 0; i <= bins; ++i) plane[i] = bin_plane(lo, hi, bins, i);
    const double scale = double(bins) / (double(hi) - double(lo));

    bin_references(refs, n, triangles, axis, plane, bins, scale, bin_box.data(), entries.data(), exits.data());

    // Right to left: boxes and exit counts of the bins right of each plane.
    Bounds acc;
    uint32_t count = 0;
    for (int i = bins - 1; i > 0; --i) {
        acc.grow(bin_box[i]);
        count += exits[i];
        right_box[i] = acc;
        right_count[i] = count;
    }
    Bounds left;
    uint32_t left_count = 0;
    for (int i = 1; i < bins; ++i) {
        left.grow(bin_box[i - 1]);
        left_count += entries[i - 1];
        if (left_count == 0 || right_count[i] == 0) continue;
        const double cost = left.area() * double(left_count) + right_box[i].area() * double(right_count[i]);
        if (cost < best.cost) {
            best.cost = cost;
            best.axis = axis;
            best.position = plane[i];
            best.left_count = left_count;
            best.right_count = right_count[i];
            best.left = left;
            best.right = right_box[i];
        }
    }
    return best;
}

}  // namespace sbvh
