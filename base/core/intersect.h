// Ray-triangle and ray-box tests shared by the verifier (core/verify.cpp) and the
// renderer's CPU reference tracer. Header-only and free of state so that an OpenCL port can
// follow it line by line.
//
// intersect_triangle() is the watertight test of Woop, Benthin & Wald, "Watertight
// Ray/Triangle Intersection", JCGT 2(1), 2013: adjoining triangles never let a ray slip
// through a shared edge or vertex. intersect_box() is a slab test that is conservative with
// respect to it, so that BVH traversal never culls a box whose triangle the test would hit.
//
// Both rely on IEEE single precision evaluated as written: no fused multiply-add
// contraction (the project builds with -ffp-contract=off; OpenCL code needs
// "#pragma OPENCL FP_CONTRACT OFF") and no fast-math. With contraction, the edge functions
// of two triangles sharing an edge are no longer exact negatives of each other and the
// watertightness argument breaks.
#pragma once

#include <glm/vec3.hpp>

#include <cmath>
#include <limits>
#include <utility>

namespace sbvh {

struct Ray {
    glm::vec3 org, dir;
    float tmin, tmax;  // hits are reported strictly inside (tmin, tmax)
};

// Per-ray constants of the watertight test, the paper's per-ray precomputation: the ray is
// translated to the origin, its dominant axis becomes z, and a shear maps its direction onto
// (0, 0, 1). Computed once per ray, reused for every triangle.
struct WatertightRay {
    glm::vec3 org;
    float tmin, tmax;
    int kx, ky, kz;    // kz: axis of the largest |dir| component
    float Sx, Sy, Sz;  // shear and scale constants

    explicit WatertightRay(const Ray& r) : org(r.org), tmin(r.tmin), tmax(r.tmax) {
        const float ax = std::fabs(r.dir.x), ay = std::fabs(r.dir.y), az = std::fabs(r.dir.z);
        kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
        kx = kz + 1 == 3 ? 0 : kz + 1;
        ky = kx + 1 == 3 ? 0 : kx + 1;
        // A negative dominant component mirrors the projection; swapping kx and ky keeps
        // the triangles' winding, and hence the sign convention of U, V, W, intact.
        if (r.dir[kz] < 0.0f) std::swap(kx, ky);
        Sx = r.dir[kx] / r.dir[kz];
        Sy = r.dir[ky] / r.dir[kz];
        Sz = 1.0f / r.dir[kz];
    }
};

// Watertight ray-triangle test, front and back faces alike. On a hit at t with
// ray.tmin < t < tmax, writes t and the barycentric coordinates (u, v) of the hit point
// p = (1 - u - v) * a + u * b + v * c and returns true. `tmax` is a parameter rather than
// ray.tmax so that closest-hit traversal can pass the nearest hit found so far.
//
// t depends only on the ray and the triangle, never on tmax, so the closest hit over a set
// of triangles is the same whatever order they are tested in.
//
// Range: everything is single precision, and T below grows like |vertex - origin|^3 /
// |dir|. With unit directions, scenes whose coordinates exceed about 1e12 (overflow) or
// stay below about 1e-12 (underflow) are missed entirely; scaling such a scene by a power
// of two, which is exact, brings it back (range_scale_exponent below; the verifier and the
// renderer's framing do so).
inline bool intersect_triangle(const WatertightRay& ray, const glm::vec3& a, const glm::vec3& b,
                               const glm::vec3& c, float tmax, float& t_out, float& u_out,
                               float& v_out) {
    // Vertices relative to the ray origin.
    const glm::vec3 A = a - ray.org;
    const glm::vec3 B = b - ray.org;
    const glm::vec3 C = c - ray.org;

    // Shear and scale so that the ray becomes the positive z axis.
    const float Ax = A[ray.kx] - ray.Sx * A[ray.kz];
    const float Ay = A[ray.ky] - ray.Sy * A[ray.kz];
    const float Bx = B[ray.kx] - ray.Sx * B[ray.kz];
    const float By = B[ray.ky] - ray.Sy * B[ray.kz];
    const float Cx = C[ray.kx] - ray.Sx * C[ray.kz];
    const float Cy = C[ray.ky] - ray.Sy * C[ray.kz];

    // Scaled barycentric coordinates: 2D edge functions of the origin against the projected
    // edges. An edge shared by two triangles yields exactly negated values in both.
    float U = Cx * By - Cy * Bx;
    float V = Ax * Cy - Ay * Cx;
    float W = Bx * Ay - By * Ax;

    // A zero in single precision may be a rounded nonzero; its sign decides which of the
    // triangles around an edge or vertex owns the ray, so recompute all three in double,
    // where the products of two floats are exact.
    if (U == 0.0f || V == 0.0f || W == 0.0f) {
        const double CxBy = double(Cx) * double(By);
        const double CyBx = double(Cy) * double(Bx);
        U = float(CxBy - CyBx);
        const double AxCy = double(Ax) * double(Cy);
        const double AyCx = double(Ay) * double(Cx);
        V = float(AxCy - AyCx);
        const double BxAy = double(Bx) * double(Ay);
        const double ByAx = double(By) * double(Ax);
        W = float(BxAy - ByAx);
    }

    // Inside means all three share a sign (either winding; zeros lie on an edge and count).
    if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return false;

    const float det = U + V + W;
    if (det == 0.0f) return false;  // degenerate triangle, or one seen exactly edge-on

    // Interpolate the scaled z coordinates to get the hit distance.
    const float Az = ray.Sz * A[ray.kz];
    const float Bz = ray.Sz * B[ray.kz];
    const float Cz = ray.Sz * C[ray.kz];
    const float T = U * Az + V * Bz + W * Cz;

    const float rcp_det = 1.0f / det;
    const float t = T * rcp_det;
    // Written so that a NaN t (overflowing or non-finite input) is a miss.
    if (!(t > ray.tmin && t < tmax)) return false;
    t_out = t;
    u_out = V * rcp_det;
    v_out = W * rcp_det;
    return true;
}

// The exponent e for which magnitude x 2^e lies in [1, 2) when the magnitude (a scene's
// largest coordinate or its diagonal) is outside [2^-20, 2^20]; 0 inside, where the tests
// above work as they are and nothing needs scaling.
inline int range_scale_exponent(double magnitude) {
    return magnitude > 0x1p20 || (magnitude > 0.0 && magnitude < 0x1p-20) ? -std::ilogb(magnitude) : 0;
}

// Conservative slab test of the box [lo, hi] against the ray org + t * dir with
// inv_dir = 1 / dir componentwise (so +-inf for a zero component). Returns true and the
// entry distance max(tmin, t_near) when the ray may touch the box within [tmin, tmax];
// touching a face or an edge counts as a hit, and an empty box (lo > hi) is never hit.
//
// Conservative means: if intersect_triangle() hits a triangle lying inside the box at t,
// then this returns true for any [tmin, tmax] containing t, with t_entry <= t. Two
// enlargements make it so:
//  - The triangle test works with float coordinates relative to the ray origin, so the hit
//    it reports may be off the exact one by a few ulps of the vertices' distance from the
//    origin (Woop et al. enlarge the bounds during traversal for this reason). The box is
//    grown by kReachUlps ulps of its largest coordinate distance from the origin, which
//    bounds that of every vertex inside it. Without this, a flat box (an axis-aligned
//    triangle) whose slab is a single t would cull hits a few ulps off that t.
//  - Ize, "Robust BVH Ray Traversal" (JCGT 2013): the slab distances carry a few roundings,
//    so widening [t_near, t_far] by 2 * gamma(3) of their magnitudes covers the exact one.
// Outside the guarantee: needle-thin or nearly edge-on triangles, whose t can be off by far
// more, and triangles clipped by a spatial split whose vertices lie far outside the leaf's
// box. The ray still crosses the box that holds the exact hit point, so only the order of
// near-tied hits can suffer. Zero direction vectors and coordinates where the triangle
// test overflows (see above) are outside it too. For a sliver the test may even report a
// hit at a point far off the triangle; the verifier leaves those out (core/verify.cpp).
//
// kBoxGrowth is that growth as a fraction of the reach: kReachUlps = 64 ulps of 2 unit
// roundoffs, 2^-17 (the kernel's BOX_GROW). A hit the verifier accepts lies within half of it.
constexpr float kBoxGrowth = 0x1p-17f;

inline bool intersect_box(const glm::vec3& lo, const glm::vec3& hi, const glm::vec3& org,
                          const glm::vec3& inv_dir, float tmin, float tmax, float& t_entry) {
    constexpr float kEps = std::numeric_limits<float>::epsilon() * 0.5f;  // unit roundoff
    constexpr float kGamma3 = 3.0f * kEps / (1.0f - 3.0f * kEps);
    constexpr float kInf = std::numeric_limits<float>::infinity();

    // Written so that NaN coordinates do not reject (the verifier reports NaN boxes).
    if (lo.x > hi.x || lo.y > hi.y || lo.z > hi.z) return false;

    float reach = 0.0f;  // largest |box coordinate - origin|; fmax skips NaN
    for (int i = 0; i < 3; ++i)
        reach = std::fmax(reach, std::fmax(std::fabs(lo[i] - org[i]), std::fabs(hi[i] - org[i])));
    const float grow = kBoxGrowth * reach;

    float t_near = -kInf, t_far = kInf;
    for (int i = 0; i < 3; ++i) {
        const float d_lo = (lo[i] - org[i]) - grow;
        const float d_hi = (hi[i] - org[i]) + grow;
        if (std::isinf(inv_dir[i])) {
            // The ray never moves along this axis: the slab holds it for every t or for
            // none. Deciding it here avoids 0 * inf = NaN for an origin on a face.
            if (!(d_lo <= 0.0f && d_hi >= 0.0f)) return false;
            continue;
        }
        // Entry and exit planes by the direction's sign; d_lo <= d_hi, so t0 <= t1.
        const bool forward = inv_dir[i] >= 0.0f;
        const float t0 = (forward ? d_lo : d_hi) * inv_dir[i];
        const float t1 = (forward ? d_hi : d_lo) * inv_dir[i];
        if (t0 > t_near) t_near = t0;  // comparisons skip a NaN
        if (t1 < t_far) t_far = t1;
    }
    t_near -= std::fabs(t_near) * (2.0f * kGamma3);
    t_far += std::fabs(t_far) * (2.0f * kGamma3);

    const float enter = t_near > tmin ? t_near : tmin;
    const float leave = t_far < tmax ? t_far : tmax;
    if (enter > leave) return false;
    t_entry = enter;
    return true;
}

}  // namespace sbvh
