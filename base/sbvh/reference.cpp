#include "reference.h"

#include <algorithm>
#include <cmath>

namespace sbvh {
namespace {

// Grows `lo`/`hi` by the point p + (q - p) t, with its coordinate along `axis` set to x.
// The point is computed in double (no overflow for any float input) and widened by a bound
// on the rounding error of that computation and of the conversion to float, so the box
// stays conservative without branches in this innermost loop.
void grow_by_edge_point(Vec3& lo, Vec3& hi, const Vec3& p, const Vec3& q, double t, int axis, float x) {
    for (int k = 0; k < 3; ++k) {
        const double pk = p[k], qk = q[k];
        const double y = pk + (qk - pk) * t;
        const double err = std::fabs(y) * 0x1p-22 + (std::fabs(pk) + std::fabs(qk)) * 0x1p-48 + 0x1p-149;
        lo[k] = std::min(lo[k], float(y - err));
        hi[k] = std::max(hi[k], float(y + err));
    }
    lo[axis] = std::min(lo[axis], x);
    hi[axis] = std::max(hi[axis], x);
}

}  // namespace

void split_reference(const Triangle& triangle, const Bounds& box, int axis, float plane,
                     Bounds& left, Bounds& right) {
    left = Bounds::empty();
    right = Bounds::empty();
    // Walk the three edges: each vertex goes to its side(s), and each edge that crosses the
    // plane contributes its crossing point to both. The crossing is computed in double so
    // that huge coordinates cannot overflow and rounding is outward.
    for (int e = 0; e < 3; ++e) {
        const Vec3& p = triangle.v[e];
        const Vec3& q = triangle.v[(e + 1) % 3];
        const float pa = p[axis], qa = q[axis];
        if (pa <= plane) left.grow(p);
        if (pa >= plane) right.grow(p);
        if ((pa < plane && qa > plane) || (pa > plane && qa < plane)) {
            const double t = (double(plane) - double(pa)) / (double(qa) - double(pa));
            Bounds crossing;
            grow_by_edge_point(crossing.lo, crossing.hi, p, q, t, axis, plane);
            left.grow(crossing);
            right.grow(crossing);
        }
    }
    if (!left.is_empty()) left.hi[axis] = std::min(left.hi[axis], plane);
    if (!right.is_empty()) right.lo[axis] = std::max(right.lo[axis], plane);
    left = intersect(left, box);
    right = intersect(right, box);
}

}  // namespace sbvh

namespace sbvh {
namespace {

// chop_reference with its axis known at compile time: every coordinate is then a register
// rather than an element picked at run time, which keeps the boxes below out of memory.
template <int axis>
void chop_along(const Triangle& triangle, const Bounds& box, const float* planes, int first, int last,
                Bounds* slab_boxes) {
    // Vertices sorted along the axis: a <= b <= c. The triangle's cross-section at x is the
    // segment between edge ac and edge ab (x < b) or bc (x >= b), so each plane costs two
    // interpolations, and a slab's part is bounded by its two cross-sections and the
    // vertices between them.
    const Vec3* v[3] = {&triangle.v[0], &triangle.v[1], &triangle.v[2]};
    if ((*v[1])[axis] < (*v[0])[axis]) std::swap(v[0], v[1]);
    if ((*v[2])[axis] < (*v[1])[axis]) std::swap(v[1], v[2]);
    if ((*v[1])[axis] < (*v[0])[axis]) std::swap(v[0], v[1]);
    const Vec3& a = *v[0];
    const Vec3& b = *v[1];
    const Vec3& c = *v[2];
    const double ax = a[axis], bx = b[axis], cx = c[axis];
    // Reciprocal extents of the edges; an edge parallel to the planes never gets used with a
    // plane strictly inside it, and its 0 keeps t finite.
    const double inv_ac = cx > ax ? 1.0 / (cx - ax) : 0.0;
    const double inv_ab = bx > ax ? 1.0 / (bx - ax) : 0.0;
    const double inv_bc = cx > bx ? 1.0 / (cx - bx) : 0.0;

    // Cross-sections are computed and merged in double; only each slab's finished box is
    // rounded to float, widened by a bound on the error of both steps (a few units in the
    // last place of the triangle's largest coordinate). Along the axis every value is a plane
    // or a vertex, exact already.
    //
    // Each array starts on 16 bytes, since the compiler moves lo[0..1] and hi[0..1] as 16-byte
    // pairs: a pair at 8 mod 16 on the stack straddles two cache lines in one of four stack
    // depths (a split store, then loads that cannot forward from it). Which depth a call gets
    // depends on the OpenMP call chain above it: with hi at 8 mod 16, clang's Taskloop spent 40%
    // more time in this function than Tasks at 2 threads, for the same calls.
    struct BoxD {
        alignas(16) double lo[3] = {INFINITY, INFINITY, INFINITY};
        alignas(16) double hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        void grow(double x, double y, double z) {
            const double p[3] = {x, y, z};
            for (int k = 0; k < 3; ++k) {
                lo[k] = std::min(lo[k], p[k]);
                hi[k] = std::max(hi[k], p[k]);
            }
        }
        void grow(const Vec3& p) { grow(p.x, p.y, p.z); }
        void grow(const BoxD& o) {
            for (int k = 0; k < 3; ++k) {
                lo[k] = std::min(lo[k], o.lo[k]);
                hi[k] = std::max(hi[k], o.hi[k]);
            }
        }
    };
    double err[3];
    for (int k = 0; k < 3; ++k)
        err[k] = k == axis ? 0.0
                           : std::max({std::fabs(a[k]), std::fabs(b[k]), std::fabs(c[k])}) * 0x1p-22 + 0x1p-149;

    auto edge_point = [&](BoxD& out, const Vec3& p, const Vec3& q, double t) {
        out.grow(p.x + (double(q.x) - p.x) * t, p.y + (double(q.y) - p.y) * t, p.z + (double(q.z) - p.z) * t);
    };
    auto cross_section = [&](float x, BoxD& out) {
        const double xd = x;
        edge_point(out, a, c, (xd - ax) * inv_ac);
        if (xd < bx) edge_point(out, a, b, (xd - ax) * inv_ab);
        else edge_point(out, b, c, (xd - bx) * inv_bc);
        out.lo[axis] = out.hi[axis] = xd;
    };

    BoxD left_section;  // cross-section at the slab's left plane
    for (int i = first; i <= last; ++i) {
        BoxD piece = left_section;
        if (i < last) {
            BoxD right_section;
            cross_section(planes[i + 1], right_section);
            piece.grow(right_section);
            left_section = right_section;
        }
        const float lo = planes[i], hi = planes[i + 1];
        for (const Vec3* p : v)
            if ((i == first || (*p)[axis] >= lo) && (i == last || (*p)[axis] <= hi)) piece.grow(*p);
        Bounds rounded;
        for (int k = 0; k < 3; ++k) {
            rounded.lo[k] = float(piece.lo[k] - err[k]);
            rounded.hi[k] = float(piece.hi[k] + err[k]);
        }
        slab_boxes[i].grow(intersect(rounded, box));
    }
}

}  // namespace

void chop_reference(const Triangle& triangle, const Bounds& box, int axis, const float* planes,
                    int first, int last, Bounds* slab_boxes) {
    switch (axis) {
    case 0: return chop_along<0>(triangle, box, planes, first, last, slab_boxes);
    case 1: return chop_along<1>(triangle, box, planes, first, last, slab_boxes);
    default: return chop_along<2>(triangle, box, planes, first, last, slab_boxes);
    }
}

}  // namespace sbvh
