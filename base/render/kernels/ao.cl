// Ambient occlusion over a 2-wide BVH (render/gpu_bvh.h), OpenCL C 1.2.
// Kernel `ao`: one work-item per 4 x 2 pixel block; the block's primary rays (closest hit)
// form one packet of 8, then each hit pixel traces its `spp` AO rays (any hit) in packets
// of 8 that share the pixel's AO origin. Kernel `trace`: single rays, for tests.
// The maths repeats core/intersect.h (watertight triangles, robust boxes) and
// render/ao_math.h (random numbers, sampling) operation for operation, so that the CPU
// reference computes the same bits; change them together. The host builds with
// -cl-fp32-correctly-rounded-divide-sqrt and STACK_SIZE >= tree depth + 2.
//
// Where the time goes (PoCL 3.1, 2 cores, 512x512, 16 spp): about 70% in the AO packets'
// traversal (the box tests are inlined there), 10-15% in their triangle tests, 5-8% in the
// primary packets, the rest in sampling and work-group glue. Going from single rays to
// packets gave about 3x; the box maths is vector code, so node fetches (cache misses on
// large trees such as the dragon) are what remains.

#pragma OPENCL FP_CONTRACT OFF
#pragma OPENCL EXTENSION cl_khr_fp64 : enable

#ifndef STACK_SIZE
#define STACK_SIZE 64
#endif

// Nodes are culled against the best hit so far times this, not the best hit itself: a box
// entry rounded a few ulps past the hit of a triangle inside it must not make the result
// depend on the order in which the triangles were found.
#define CULL_SCALE (1.0f + 0x1p-18f)

// ---- random numbers and sampling (render/ao_math.h) ---------------------------------

inline uint pcg_hash(uint v) {
    const uint state = v * 747796405u + 2891336453u;
    const uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

inline uint sample_state(uint pixel, uint sample, uint seed) {
    return pcg_hash(pixel ^ pcg_hash(sample ^ pcg_hash(seed)));
}

inline float next_float(uint* state) {
    *state = pcg_hash(*state);
    return (float)(*state >> 8) * (1.0f / 16777216.0f);
}

inline float3 normalized(float3 v) {
    const float len = sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    return (float3)(v.x / len, v.y / len, v.z / len);
}

#define MAX_DISK_TRIES 16

inline float3 cosine_direction(float3 n, uint* state) {
    float x = 0.0f, y = 0.0f;
    for (int i = 0; i < MAX_DISK_TRIES; ++i) {
        const float px = 2.0f * next_float(state) - 1.0f;
        const float py = 2.0f * next_float(state) - 1.0f;
        if (px * px + py * py < 1.0f) {
            x = px;
            y = py;
            break;
        }
    }
    const float z = sqrt(fmax(0.0f, 1.0f - x * x - y * y));
    const float sign = copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    const float3 t = (float3)(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    const float3 s = (float3)(b, sign + n.y * n.y * a, -n.y);
    return (float3)(x * t.x + y * s.x + z * n.x, x * t.y + y * s.y + z * n.y, x * t.z + y * s.z + z * n.z);
}

inline float3 facing_normal(float3 a, float3 b, float3 c, float3 dir) {
    const float3 e1 = (float3)(b.x - a.x, b.y - a.y, b.z - a.z);
    const float3 e2 = (float3)(c.x - a.x, c.y - a.y, c.z - a.z);
    float3 n = (float3)(e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x);
    const float len2 = n.x * n.x + n.y * n.y + n.z * n.z;
    if (!(len2 > 0.0f) || isinf(len2)) return (float3)(-dir.x, -dir.y, -dir.z);
    n = normalized(n);
    if (n.x * dir.x + n.y * dir.y + n.z * dir.z > 0.0f) n = (float3)(-n.x, -n.y, -n.z);
    return n;
}

inline float3 offset_origin(float3 org, float3 dir, float t, float3 n, float eps_floor) {
    const float3 p = (float3)(org.x + t * dir.x, org.y + t * dir.y, org.z + t * dir.z);
    const float m = fmax(fmax(fabs(p.x), fabs(p.y)), fabs(p.z));
    const float eps = 1e-5f * (m + t) + eps_floor;
    return (float3)(p.x + eps * n.x, p.y + eps * n.y, p.z + eps * n.z);
}

// ---- intersection (core/intersect.h) ----------------------------------------------

inline float component(float3 v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }

// WatertightRay plus what the box test needs, laid out for a node's two children at once:
// lanes 0-2 and 3-5 of the float8 values repeat x, y, z (lanes 6-7 are unused).
typedef struct {
    float8 org, inv_dir;
    int8 flat;             // isinf(inv_dir): the ray does not move along that axis
    int8 forward;          // inv_dir >= 0
    int kx, ky, kz;        // kz: axis of the largest |dir| component
    float sx, sy, sz;      // shear and scale constants
    float ox, oy, oz;      // origin components kx, ky, kz
    float tmin;
} Ray;

inline Ray make_ray(float3 org, float3 dir, float tmin) {
    Ray r;
    r.tmin = tmin;
    const float3 inv = (float3)(1.0f / dir.x, 1.0f / dir.y, 1.0f / dir.z);
    r.org = (float8)(org, org, 0.0f, 0.0f);
    r.inv_dir = (float8)(inv, inv, 0.0f, 0.0f);
    r.flat = isinf(r.inv_dir);
    r.forward = r.inv_dir >= 0.0f;
    const float ax = fabs(dir.x), ay = fabs(dir.y), az = fabs(dir.z);
    const int kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
    int kx = kz + 1 == 3 ? 0 : kz + 1;
    int ky = kx + 1 == 3 ? 0 : kx + 1;
    const float dz = component(dir, kz);
    if (dz < 0.0f) {
        const int tmp = kx;
        kx = ky;
        ky = tmp;
    }
    r.kx = kx;
    r.ky = ky;
    r.kz = kz;
    r.sx = component(dir, kx) / dz;
    r.sy = component(dir, ky) / dz;
    r.sz = 1.0f / dz;
    r.ox = component(org, kx);
    r.oy = component(org, ky);
    r.oz = component(org, kz);
    return r;
}

// intersect_box() of intersect.h for both children of the node at `node`: the slab test
// grown by 64 ulps of each box's reach from the origin and widened by 2 gamma(3), so that
// it never culls a box holding a triangle that intersect_triangle() hits. Each lane does
// what the C++ loop does for one axis of one box; the maxima and minima over the axes
// are the same whatever their order, so the answers are the C++ function's.
// Box maths never sees NaN on a valid tree (finite boxes; axes without motion are replaced
// by +-inf before any comparison), so plain compare-and-pick maxima, one instruction each,
// stand in for fmax/fmin and their NaN handling.
#define MAX(a, b) select((b), (a), (a) > (b))
#define MIN(a, b) select((b), (a), (a) < (b))
#define BOX_GROW 0x1p-17f          /* kReachUlps * 2 * unit roundoff */
#define BOX_WIDEN 0x1.800004p-22f  /* 2 * gamma(3), as the C++ constant rounds */

inline float box_enter_leave(float near, float far, float tmin, float tmax, bool outside, float* t_entry) {
    near -= fabs(near) * BOX_WIDEN;
    far += fabs(far) * BOX_WIDEN;
    const float enter = near > tmin ? near : tmin;
    const float leave = far < tmax ? far : tmax;
    *t_entry = enter;
    return !outside && enter <= leave;
}

inline void intersect_children(const __global float* node, const Ray* r, float tmax, bool* h0, bool* h1, float* t0,
                               float* t1) {
    const float8 lo = vload8(0, node), hi = vload8(1, node);
    const float8 dl = lo - r->org, dh = hi - r->org;
    const float8 a = MAX(fabs(dl), fabs(dh));
    const float g0 = BOX_GROW * MAX(0.0f, MAX(MAX(a.s0, a.s1), a.s2));
    const float g1 = BOX_GROW * MAX(0.0f, MAX(MAX(a.s3, a.s4), a.s5));
    const float8 g = (float8)(g0, g0, g0, g1, g1, g1, 0.0f, 0.0f);
    const float8 d_lo = dl - g, d_hi = dh + g;
    // Entry and exit planes by the direction's sign; an axis the ray does not move along
    // constrains nothing (+-inf), but rejects the box when the origin is outside its slab.
    const float8 ta = select((float8)(-INFINITY), select(d_hi, d_lo, r->forward) * r->inv_dir, ~r->flat);
    const float8 tb = select((float8)(INFINITY), select(d_lo, d_hi, r->forward) * r->inv_dir, ~r->flat);
    const int8 out = (r->flat & ~((d_lo <= 0.0f) & (d_hi >= 0.0f))) | (lo > hi);
    *h0 = box_enter_leave(MAX(MAX(ta.s0, ta.s1), ta.s2), MIN(MIN(tb.s0, tb.s1), tb.s2), r->tmin, tmax,
                          (out.s0 | out.s1 | out.s2) != 0, t0);
    *h1 = box_enter_leave(MAX(MAX(ta.s3, ta.s4), ta.s5), MIN(MIN(tb.s3, tb.s4), tb.s5), r->tmin, tmax,
                          (out.s3 | out.s4 | out.s5) != 0, t1);
}

// intersect_triangle() of intersect.h (Woop, Benthin and Wald 2013) on the triangle whose
// vertices start at v (x, y, z, w per vertex): hits with tmin < t < tmax. Component k of
// (vertex - org) is read as vertex[k] - org[k], the same subtraction.
inline bool intersect_triangle(const __global float* v, const Ray* r, float tmax, float* t_out) {
    const float az = v[r->kz] - r->oz, bz = v[4 + r->kz] - r->oz, cz = v[8 + r->kz] - r->oz;
    const float Ax = (v[r->kx] - r->ox) - r->sx * az;
    const float Ay = (v[r->ky] - r->oy) - r->sy * az;
    const float Bx = (v[4 + r->kx] - r->ox) - r->sx * bz;
    const float By = (v[4 + r->ky] - r->oy) - r->sy * bz;
    const float Cx = (v[8 + r->kx] - r->ox) - r->sx * cz;
    const float Cy = (v[8 + r->ky] - r->oy) - r->sy * cz;
    float U = Cx * By - Cy * Bx;
    float V = Ax * Cy - Ay * Cx;
    float W = Bx * Ay - By * Ax;
    if (U == 0.0f || V == 0.0f || W == 0.0f) {
        // Products of two floats are exact in double: the signs on an edge are then right.
        U = (float)((double)Cx * (double)By - (double)Cy * (double)Bx);
        V = (float)((double)Ax * (double)Cy - (double)Ay * (double)Cx);
        W = (float)((double)Bx * (double)Ay - (double)By * (double)Ax);
    }
    if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return false;
    const float det = U + V + W;
    if (det == 0.0f) return false;
    const float T = U * (r->sz * az) + V * (r->sz * bz) + W * (r->sz * cz);
    const float t = T * (1.0f / det);
    if (!(t > r->tmin && t < tmax)) return false;
    *t_out = t;
    return true;
}

// ---- traversal -----------------------------------------------------------------------

// Closest hit, ties to the smaller triangle id, so that the answer does not depend on the
// order in which nodes and triangles are visited. Returns the hit's index in `tris`, or -1.
inline int closest_hit(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                       const Ray* r, float tmax, float* t_hit) {
    float best_t = tmax;
    uint best_id = 0xffffffffu;
    int best = -1;
    int stack[STACK_SIZE];
    float stack_t[STACK_SIZE];
    int sp = 0;
    int cur = 0;
    for (;;) {
        if (cur >= 0) {
            const __global float* n = nodes + 16 * cur;
            float t0, t1;
            bool h0, h1;
            intersect_children(n, r, best_t * CULL_SCALE, &h0, &h1, &t0, &t1);
            int c0 = as_int(n[6]), c1 = as_int(n[7]);
            if (h0 && h1) {
                if (t1 < t0) {
                    const int c = c0;
                    c0 = c1;
                    c1 = c;
                    const float t = t0;
                    t0 = t1;
                    t1 = t;
                }
                stack[sp] = c1;
                stack_t[sp] = t1;
                ++sp;
                cur = c0;
                continue;
            }
            if (h0 || h1) {
                cur = h0 ? c0 : c1;
                continue;
            }
        } else {
            const uint2 leaf = leaves[~cur];
            for (uint i = leaf.x; i < leaf.x + leaf.y; ++i) {
                const __global float* v = (const __global float*)(tris + 3 * i);
                float t;
                if (intersect_triangle(v, r, best_t * CULL_SCALE, &t) && t < tmax) {
                    const uint id = as_uint(v[3]);
                    if (t < best_t || (t == best_t && id < best_id)) {
                        best_t = t;
                        best_id = id;
                        best = (int)i;
                    }
                }
            }
        }
        // Pop the next subtree that may still hold a closer hit.
        bool found = false;
        while (sp > 0) {
            --sp;
            if (stack_t[sp] <= best_t * CULL_SCALE) {
                cur = stack[sp];
                found = true;
                break;
            }
        }
        if (!found) break;
    }
    *t_hit = best_t;
    return best;
}

// Any hit with t <= tmax: the first one found ends the walk.
inline bool occluded(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                     const Ray* r, float tmax) {
    int stack[STACK_SIZE];
    int sp = 0;
    int cur = 0;
    for (;;) {
        if (cur >= 0) {
            const __global float* n = nodes + 16 * cur;
            float t0, t1;
            bool h0, h1;
            intersect_children(n, r, tmax, &h0, &h1, &t0, &t1);
            int c0 = as_int(n[6]), c1 = as_int(n[7]);
            if (h0 && h1) {
                if (t1 < t0) {
                    const int c = c0;
                    c0 = c1;
                    c1 = c;
                }
                stack[sp++] = c1;
                cur = c0;
                continue;
            }
            if (h0 || h1) {
                cur = h0 ? c0 : c1;
                continue;
            }
        } else {
            const uint2 leaf = leaves[~cur];
            for (uint i = leaf.x; i < leaf.x + leaf.y; ++i) {
                float t;
                if (intersect_triangle((const __global float*)(tris + 3 * i), r, tmax, &t)) return true;
            }
        }
        if (sp == 0) return false;
        cur = stack[--sp];
    }
}

// ---- AO ray packets -------------------------------------------------------------------
// A pixel's AO rays share their origin, so they are traced PACKET at a time, one per
// float8 lane: per box, the offsets from the origin and the growth of intersect_box() are
// the same for every lane and computed once; only the slab distances are per lane. Every
// lane evaluates exactly the single-ray tests above, so the packet finds, for each ray,
// whether any triangle in (0, tmax) is hit, which is what occluded() finds: the result
// does not depend on the packet's (or the tree's) visiting order.

#define PACKET 8

typedef struct {
    float8 inv_x, inv_y, inv_z;
    int8 flat_x, flat_y, flat_z;         // isinf(inv): no motion along that axis
    bool any_flat;
    int8 kx1, kx2, ky1, ky2, kz1, kz2;   // masks k == 1, k == 2 of the permutation
    float8 sx, sy, sz;
} Packet;

inline float8 pick(float3 v, int8 is1, int8 is2) {
    return select(select((float8)(v.x), (float8)(v.y), is1), (float8)(v.z), is2);
}

inline float8 pick8(float8 x, float8 y, float8 z, int8 k) { return select(select(x, y, k == 1), z, k == 2); }

inline Packet make_packet(float8 dx, float8 dy, float8 dz) {
    Packet p;
    p.inv_x = 1.0f / dx;
    p.inv_y = 1.0f / dy;
    p.inv_z = 1.0f / dz;
    p.flat_x = isinf(p.inv_x);
    p.flat_y = isinf(p.inv_y);
    p.flat_z = isinf(p.inv_z);
    p.any_flat = any(p.flat_x | p.flat_y | p.flat_z);
    const float8 ax = fabs(dx), ay = fabs(dy), az = fabs(dz);
    const int8 kz = select(select((int8)(2), (int8)(1), ay > az), select((int8)(2), (int8)(0), ax > az), ax > ay);
    int8 kx = select(kz + 1, (int8)(0), kz == 2);
    int8 ky = select(kx + 1, (int8)(0), kx == 2);
    const float8 d_kz = pick8(dx, dy, dz, kz);
    const int8 neg = d_kz < 0.0f;
    const int8 kx0 = kx;
    kx = select(kx, ky, neg);
    ky = select(ky, kx0, neg);
    p.kx1 = kx == 1;
    p.kx2 = kx == 2;
    p.ky1 = ky == 1;
    p.ky2 = ky == 2;
    p.kz1 = kz == 1;
    p.kz2 = kz == 2;
    p.sx = pick8(dx, dy, dz, kx) / d_kz;
    p.sy = pick8(dx, dy, dz, ky) / d_kz;
    p.sz = 1.0f / d_kz;
    return p;
}

// One slab of intersect_box() for all lanes. For lanes that move along the axis (inv
// finite and nonzero, d_lo <= d_hi) min/max of the two plane distances are the entry and
// exit picked by the direction's sign; the rare packet with a lane that does not move
// along some axis takes the general path.
inline void packet_slab(float d_lo, float d_hi, float8 inv, int8 flat, bool any_flat, float8* t_near,
                        float8* t_far, int8* out) {
    const float8 ta = d_lo * inv, tb = d_hi * inv;
    float8 t0 = MIN(ta, tb), t1 = MAX(ta, tb);
    if (any_flat) {
        t0 = select(t0, (float8)(-INFINITY), flat);
        t1 = select(t1, (float8)(INFINITY), flat);
        if (!(d_lo <= 0.0f && d_hi >= 0.0f)) *out |= flat;
    }
    *t_near = MAX(*t_near, t0);
    *t_far = MIN(*t_far, t1);
}

// Lanes of `live` whose ray enters child `side` of `node` within (0, tmax); *gap: squared
// distance from the shared origin to the box, which orders the children near first.
inline __attribute__((always_inline)) int8 packet_box(const __global float* node, int side, float3 org,
                                                      const Packet* p, float8 tmax, int8 live, float* gap) {
    const float3 lo = vload3(0, node + 3 * side), hi = vload3(0, node + 8 + 3 * side);
    const float3 dl = lo - org, dh = hi - org;
    const float3 outside = MAX(MAX(dl, -dh), (float3)(0.0f));
    *gap = dot(outside, outside);
    if (lo.x > hi.x || lo.y > hi.y || lo.z > hi.z) return (int8)(0);
    const float3 a = MAX(fabs(dl), fabs(dh));
    const float grow = BOX_GROW * MAX(0.0f, MAX(MAX(a.x, a.y), a.z));
    const float3 d_lo = dl - grow, d_hi = dh + grow;
    float8 t_near = (float8)(-INFINITY), t_far = (float8)(INFINITY);
    int8 out = (int8)(0);
    packet_slab(d_lo.x, d_hi.x, p->inv_x, p->flat_x, p->any_flat, &t_near, &t_far, &out);
    packet_slab(d_lo.y, d_hi.y, p->inv_y, p->flat_y, p->any_flat, &t_near, &t_far, &out);
    packet_slab(d_lo.z, d_hi.z, p->inv_z, p->flat_z, p->any_flat, &t_near, &t_far, &out);
    t_near -= fabs(t_near) * BOX_WIDEN;
    t_far += fabs(t_far) * BOX_WIDEN;
    // intersect_box()'s clamps to [tmin, tmax] = [0, tmax]; NaN cannot occur here.
    const float8 enter = MAX(t_near, (float8)(0.0f)), leave = MIN(t_far, tmax);
    return live & ~out & (enter <= leave);
}

// Lanes of `live` that hit the triangle at v within (0, tmax), at distances *t_out:
// intersect_triangle() per lane.
inline int8 packet_triangle(const __global float* v, float3 org, const Packet* p, float8 tmax, int8 live,
                            float8* t_out) {
    const float3 A = vload3(0, v) - org, B = vload3(0, v + 4) - org, C = vload3(0, v + 8) - org;
    const float8 az = pick(A, p->kz1, p->kz2), bz = pick(B, p->kz1, p->kz2), cz = pick(C, p->kz1, p->kz2);
    const float8 Ax = pick(A, p->kx1, p->kx2) - p->sx * az, Ay = pick(A, p->ky1, p->ky2) - p->sy * az;
    const float8 Bx = pick(B, p->kx1, p->kx2) - p->sx * bz, By = pick(B, p->ky1, p->ky2) - p->sy * bz;
    const float8 Cx = pick(C, p->kx1, p->kx2) - p->sx * cz, Cy = pick(C, p->ky1, p->ky2) - p->sy * cz;
    float8 U = Cx * By - Cy * Bx;
    float8 V = Ax * Cy - Ay * Cx;
    float8 W = Bx * Ay - By * Ax;
    const int8 zero = (U == 0.0f) | (V == 0.0f) | (W == 0.0f);
    if (any(zero & live)) {
        const double8 ax = convert_double8(Ax), ay = convert_double8(Ay), bx = convert_double8(Bx);
        const double8 by = convert_double8(By), cx = convert_double8(Cx), cy = convert_double8(Cy);
        U = select(U, convert_float8(cx * by - cy * bx), zero);
        V = select(V, convert_float8(ax * cy - ay * cx), zero);
        W = select(W, convert_float8(bx * ay - by * ax), zero);
    }
    const int8 inside = ~(((U < 0.0f) | (V < 0.0f) | (W < 0.0f)) & ((U > 0.0f) | (V > 0.0f) | (W > 0.0f)));
    const float8 det = U + V + W;
    const float8 T = U * (p->sz * az) + V * (p->sz * bz) + W * (p->sz * cz);
    const float8 t = T * (1.0f / det);
    *t_out = t;
    return live & inside & (det != 0.0f) & (t > 0.0f) & (t < tmax);
}

// Closest hit per lane of `active`, ties to the smaller triangle id as in closest_hit():
// *slot is the hit's index in `tris`, -1 for a miss. A lane's answer is the smallest
// (t, id) among the triangles it hits, which the packet finds whatever the visiting order,
// since every node that may hold it passes the lane's conservative box test.
inline void packet_closest(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                           float3 org, const Packet* p, int8 active, float8* t_hit, int8* slot) {
    float8 best = (float8)(INFINITY);
    uint8 best_id = (uint8)(0xffffffffu);
    int8 best_slot = (int8)(-1);
    int stack[STACK_SIZE];
    int sp = 0;
    int cur = 0;
    for (;;) {
        if (cur >= 0) {
            const __global float* n = nodes + 16 * cur;
            const float8 limit = best * CULL_SCALE;
            float g0, g1;
            const int8 h0 = packet_box(n, 0, org, p, limit, active, &g0);
            const int8 h1 = packet_box(n, 1, org, p, limit, active, &g1);
            const bool a0 = any(h0), a1 = any(h1);
            int c0 = as_int(n[6]), c1 = as_int(n[7]);
            if (a0 && a1) {
                if (g1 < g0) {
                    const int c = c0;
                    c0 = c1;
                    c1 = c;
                }
                stack[sp++] = c1;
                cur = c0;
                continue;
            }
            if (a0 || a1) {
                cur = a0 ? c0 : c1;
                continue;
            }
        } else {
            const uint2 leaf = leaves[~cur];
            for (uint i = leaf.x; i < leaf.x + leaf.y; ++i) {
                const __global float* v = (const __global float*)(tris + 3 * i);
                float8 t;
                const int8 h = packet_triangle(v, org, p, best * CULL_SCALE, active, &t);
                if (!any(h)) continue;
                const uint id = as_uint(v[3]);
                const int8 better = h & ((t < best) | ((t == best) & ((uint8)(id) < best_id)));
                best = select(best, t, better);
                best_id = select(best_id, (uint8)(id), better);
                best_slot = select(best_slot, (int8)((int)i), better);
            }
        }
        if (sp == 0) break;
        cur = stack[--sp];
    }
    *t_hit = best;
    *slot = best_slot;
}

// Lanes of `active` whose ray is blocked within (0, tmax).
inline int8 packet_occluded(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                            float3 org, const Packet* p, float tmax, int8 active) {
    int8 blocked = (int8)(0);
    int stack[STACK_SIZE];
    int sp = 0;
    int cur = 0;
    for (;;) {
        const int8 live = active & ~blocked;
        if (cur >= 0) {
            const __global float* n = nodes + 16 * cur;
            float e0, e1;
            const int8 h0 = packet_box(n, 0, org, p, (float8)(tmax), live, &e0);
            const int8 h1 = packet_box(n, 1, org, p, (float8)(tmax), live, &e1);
            const bool a0 = any(h0), a1 = any(h1);
            int c0 = as_int(n[6]), c1 = as_int(n[7]);
            if (a0 && a1) {
                if (e1 < e0) {
                    const int c = c0;
                    c0 = c1;
                    c1 = c;
                }
                stack[sp++] = c1;
                cur = c0;
                continue;
            }
            if (a0 || a1) {
                cur = a0 ? c0 : c1;
                continue;
            }
        } else {
            const uint2 leaf = leaves[~cur];
            int8 l = live;
            for (uint i = leaf.x; i < leaf.x + leaf.y; ++i) {
                float8 t;
                blocked |= packet_triangle((const __global float*)(tris + 3 * i), org, p, (float8)(tmax), l, &t);
                l = active & ~blocked;
                if (!any(l)) return blocked;
            }
        }
        if (sp == 0) return blocked;
        cur = stack[--sp];
    }
}

// A work-item renders a BLOCK_W x BLOCK_H block of pixels: their primary rays share the
// camera origin and form one packet; then each hit pixel traces its AO rays in packets.
#define BLOCK_W 4
#define BLOCK_H 2

inline float3 primary_direction(float4 corner, float4 dx, float4 dy, int x, int y) {
    const float fx = (float)x + 0.5f, fy = (float)y + 0.5f;
    return normalized((float3)(corner.x + fx * dx.x + fy * dy.x, corner.y + fx * dx.y + fy * dy.y,
                               corner.z + fx * dx.z + fy * dy.z));
}

__kernel void ao(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                 __global float* image, __global uchar* hits, float4 cam_origin, float4 cam_corner, float4 cam_dx,
                 float4 cam_dy, int width, int height, int spp, uint seed, float radius, float background,
                 float eps_floor) {
    const int x0 = (int)get_global_id(0) * BLOCK_W, y0 = (int)get_global_id(1) * BLOCK_H;
    if (x0 >= width || y0 >= height) return;
    const float3 org = cam_origin.xyz;

    // Lanes outside the image repeat the block's first pixel, masked off.
    float xs[PACKET], ys[PACKET], zs[PACKET];
    int inside[PACKET];
    for (int lane = 0; lane < PACKET; ++lane) {
        const int x = x0 + lane % BLOCK_W, y = y0 + lane / BLOCK_W;
        inside[lane] = x < width && y < height ? -1 : 0;
        const float3 d = primary_direction(cam_corner, cam_dx, cam_dy, inside[lane] ? x : x0, inside[lane] ? y : y0);
        xs[lane] = d.x;
        ys[lane] = d.y;
        zs[lane] = d.z;
    }
    const Packet primary = make_packet(vload8(0, xs), vload8(0, ys), vload8(0, zs));
    float8 t8;
    int8 slot8;
    packet_closest(nodes, leaves, tris, org, &primary, vload8(0, inside), &t8, &slot8);
    float ts[PACKET];
    int slots[PACKET];
    vstore8(t8, 0, ts);
    vstore8(slot8, 0, slots);

    for (int lane = 0; lane < PACKET; ++lane) {
        if (!inside[lane]) continue;
        const uint pixel = (uint)(y0 + lane / BLOCK_W) * (uint)width + (uint)(x0 + lane % BLOCK_W);
        if (slots[lane] < 0) {
            image[pixel] = background;
            hits[pixel] = 0;
            continue;
        }
        const float3 dir = (float3)(xs[lane], ys[lane], zs[lane]);
        const __global float4* tri = tris + 3 * slots[lane];
        const float3 n = facing_normal(tri[0].xyz, tri[1].xyz, tri[2].xyz, dir);
        const float3 ao_org = offset_origin(org, dir, ts[lane], n, eps_floor);
        int open = 0;
        for (int base = 0; base < spp; base += PACKET) {
            // Unused lanes (the last packet of an spp that is no multiple of PACKET) trace
            // the normal, masked off.
            float ax[PACKET], ay[PACKET], az[PACKET];
            const int count = min(PACKET, spp - base);
            for (int k = 0; k < PACKET; ++k) {
                float3 d = n;
                if (k < count) {
                    uint state = sample_state(pixel, (uint)(base + k), seed);
                    d = cosine_direction(n, &state);
                }
                ax[k] = d.x;
                ay[k] = d.y;
                az[k] = d.z;
            }
            const Packet pk = make_packet(vload8(0, ax), vload8(0, ay), vload8(0, az));
            const int8 active = (int8)(0, 1, 2, 3, 4, 5, 6, 7) < (int8)(count);
            const int8 blocked = packet_occluded(nodes, leaves, tris, ao_org, &pk, radius, active);
            const int4 b4 = blocked.lo + blocked.hi;
            const int2 b2 = b4.lo + b4.hi;
            open += count + (b2.x + b2.y);  // blocked lanes are -1
        }
        image[pixel] = (float)open / (float)spp;
        hits[pixel] = 1;
    }
}

// Single rays for tests: rays[2 i] = (org, tmin), rays[2 i + 1] = (dir, tmax). Writes the
// closest hit's distance and triangle id (-1: none), or with any_hit set only whether the
// ray is blocked (id 0 or -1).
__kernel void trace(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                    const __global float4* rays, __global float* t_out, __global int* id_out, int count,
                    int any_hit) {
    const int i = (int)get_global_id(0);
    if (i >= count) return;
    const float4 o = rays[2 * i], d = rays[2 * i + 1];
    const Ray r = make_ray(o.xyz, d.xyz, o.w);
    if (any_hit) {
        id_out[i] = occluded(nodes, leaves, tris, &r, d.w) ? 0 : -1;
        t_out[i] = 0.0f;
        return;
    }
    float t;
    const int hit = closest_hit(nodes, leaves, tris, &r, d.w, &t);
    id_out[i] = hit < 0 ? -1 : as_int(tris[3 * hit].w);
    t_out[i] = hit < 0 ? 0.0f : t;
}
