#include "reference.h"

#include "core/build.h"

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

// Two doubles, a point's coordinates on the two axes across the chopping axis, with the few
// operations chop_along needs: one SSE2 instruction each where the target has SSE2 (every
// x86-64), plain doubles elsewhere. Both are the same IEEE operations, so the same bits.
struct Pair {
#if defined(__SSE2__)
    __m128d v;
    Pair() = default;
    Pair(double u, double w) : v(_mm_set_pd(w, u)) {}
    explicit Pair(double x) : v(_mm_set1_pd(x)) {}
    Pair(__m128d m) : v(m) {}
    friend Pair operator+(Pair a, Pair b) { return _mm_add_pd(a.v, b.v); }
    friend Pair operator-(Pair a, Pair b) { return _mm_sub_pd(a.v, b.v); }
    friend Pair operator*(Pair a, Pair b) { return _mm_mul_pd(a.v, b.v); }
    friend Pair min(Pair a, Pair b) { return _mm_min_pd(a.v, b.v); }
    friend Pair max(Pair a, Pair b) { return _mm_max_pd(a.v, b.v); }
    double u() const { return _mm_cvtsd_f64(v); }
    double w() const { return _mm_cvtsd_f64(_mm_unpackhi_pd(v, v)); }
#else
    double pu, pw;
    Pair() = default;
    Pair(double u, double w) : pu(u), pw(w) {}
    explicit Pair(double x) : pu(x), pw(x) {}
    friend Pair operator+(Pair a, Pair b) { return {a.pu + b.pu, a.pw + b.pw}; }
    friend Pair operator-(Pair a, Pair b) { return {a.pu - b.pu, a.pw - b.pw}; }
    friend Pair operator*(Pair a, Pair b) { return {a.pu * b.pu, a.pw * b.pw}; }
    friend Pair min(Pair a, Pair b) { return {a.pu < b.pu ? a.pu : b.pu, a.pw < b.pw ? a.pw : b.pw}; }
    friend Pair max(Pair a, Pair b) { return {a.pu > b.pu ? a.pu : b.pu, a.pw > b.pw ? a.pw : b.pw}; }
    double u() const { return pu; }
    double w() const { return pw; }
#endif
};

// The slabs of [first, last] that hold a vertex at x along the axis: slab i holds it when x
// lies in [planes[i], planes[i + 1]], the first slab reaching out to -inf and the last to +inf.
// The planes are non-decreasing, so these slabs are one run, [lo, hi] (never empty). The
// search starts from the end `from` names (the lowest vertex is near the first slab, the
// highest near the last), or is binary; a template argument, so that gcc inlines each call
// (a run-time choice it kept out of line: 4% of its instructions on bunny).
enum class From { First, Last, Middle };
template <From from>
void slabs_holding(float x, const float* planes, int first, int last, int& lo, int& hi) {
    if constexpr (from == From::First) {
        for (lo = first; lo < last && planes[lo + 1] < x;) ++lo;
        for (hi = lo; hi < last && planes[hi + 1] <= x;) ++hi;
    } else if constexpr (from == From::Last) {
        for (hi = last; hi > first && planes[hi] > x;) --hi;
        for (lo = hi; lo > first && planes[lo] >= x;) --lo;
    } else {
        lo = int(std::lower_bound(planes + first + 1, planes + last + 1, x) - planes) - 1;
        hi = int(std::upper_bound(planes + lo + 1, planes + last + 1, x) - planes) - 1;
    }
}

// chop_reference with its axis known at compile time: the two other axes, u and w, are then
// fixed lanes of a Pair.
template <int axis>
void chop_along(const Triangle& triangle, const Bounds& box, const float* planes, int first, int last,
                Bounds* slab_boxes) {
    constexpr int u = (axis + 1) % 3, w = (axis + 2) % 3;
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
    auto across = [](const Vec3& p) { return Pair(p[u], p[w]); };
    const Pair pa = across(a), pb = across(b), ac = across(c) - pa, ab = pb - pa, bc = across(c) - pb;
    auto largest = [&](int k) { return std::max({std::fabs(a[k]), std::fabs(b[k]), std::fabs(c[k])}); };
    const Pair err = Pair(largest(u), largest(w)) * Pair(0x1p-22) + Pair(0x1p-149);

    // Every part grows its slab's box by its bounds widened by err and clipped to `box`. These
    // steps are monotone in each coordinate, so a slab's box grown by each of its bounding
    // points in turn is the box grown by their union: the sections and the vertices can go in
    // separately. Clipping in double before rounding gives the float clip of the rounded value.
    const Pair box_lo(box.lo[u], box.lo[w]), box_hi(box.hi[u], box.hi[w]);
    auto grow_slab = [&](int i, Pair lo, Pair hi, double x_lo, double x_hi) {
        lo = max(lo - err, box_lo);
        hi = min(hi + err, box_hi);
        Bounds& out = slab_boxes[i];
        out.lo[u] = std::min(out.lo[u], float(lo.u()));
        out.lo[w] = std::min(out.lo[w], float(lo.w()));
        out.lo[axis] = std::min(out.lo[axis], std::max(float(x_lo), box.lo[axis]));
        out.hi[u] = std::max(out.hi[u], float(hi.u()));
        out.hi[w] = std::max(out.hi[w], float(hi.w()));
        out.hi[axis] = std::max(out.hi[axis], std::min(float(x_hi), box.hi[axis]));
    };

    // The cross-sections at the planes inside [first, last]: slab i lies between the sections
    // at planes i and i + 1, the first slab has none on its left, the last none on its right.
    // Each section is computed once, for both slabs it bounds.
    auto section = [&](double x, Pair& lo, Pair& hi) {
        const Pair p1 = pa + ac * Pair((x - ax) * inv_ac);
        const Pair p2 = x < bx ? pa + ab * Pair((x - ax) * inv_ab) : pb + bc * Pair((x - bx) * inv_bc);
        lo = min(p1, p2);
        hi = max(p1, p2);
    };
    // The slabs that hold each vertex: one, or two where it lies on a plane. The lowest is
    // found from the first slab, the highest from the last.
    int held_lo[3], held_hi[3];
    slabs_holding<From::First>(a[axis], planes, first, last, held_lo[0], held_hi[0]);
    slabs_holding<From::Middle>(b[axis], planes, first, last, held_lo[1], held_hi[1]);
    slabs_holding<From::Last>(c[axis], planes, first, last, held_lo[2], held_hi[2]);
    // The lowest vertex held by the first slab alone and the highest by the last alone (most
    // chops) join those slabs' sections; any other vertex grows its slabs on its own.
    bool joined[3] = {false, false, false};
    if (first < last) {
        joined[0] = held_lo[0] == first && held_hi[0] == first;
        joined[2] = held_lo[2] == last && held_hi[2] == last;
        const float x_first = planes[first + 1];
        Pair left_lo, left_hi;  // the section at slab i's left plane
        section(x_first, left_lo, left_hi);
        if (joined[0])
            grow_slab(first, min(left_lo, pa), max(left_hi, pa), std::min(double(x_first), ax), x_first);
        else
            grow_slab(first, left_lo, left_hi, x_first, x_first);
        for (int i = first + 1; i < last; ++i) {
            Pair right_lo, right_hi;
            section(planes[i + 1], right_lo, right_hi);
            grow_slab(i, min(left_lo, right_lo), max(left_hi, right_hi), planes[i], planes[i + 1]);
            left_lo = right_lo;
            left_hi = right_hi;
        }
        const float x_last = planes[last];
        if (joined[2]) {
            const Pair pc = across(c);
            grow_slab(last, min(left_lo, pc), max(left_hi, pc), x_last, std::max(double(x_last), cx));
        } else {
            grow_slab(last, left_lo, left_hi, x_last, x_last);
        }
    }
    for (int n = 0; n < 3; ++n) {
        if (joined[n]) continue;
        const Vec3& p = *v[n];
        for (int i = held_lo[n]; i <= held_hi[n]; ++i) grow_slab(i, across(p), across(p), p[axis], p[axis]);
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
