// The OpenCL ambient-occlusion renderer against its CPU reference: same images on several
// scenes, the kernel's traversal hit for hit with the CPU's, images independent of the
// tree's node order, no leaks through shared edges and vertices of closed meshes, and bad
// arguments rejected. OpenCL tests skip (with a message) on machines without an OpenCL
// platform.
#include "app/cmd_render.h"
#include "app/render_camera.h"
#include "app/runtime.h"
#include "render/ao_math.h"
#include "render/ao_types.h"
#include "render/camera.h"
#include "render/framing.h"
#include "render/cpu_reference.h"
#include "render/gpu_bvh.h"
#include "render/image_io.h"
#include "render/opencl_renderer.h"
#include "core/build.h"
#include "scene/generators.h"
#include "scene/scene.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <string>

// The tests link the serial base's identity (sbvh_identity_NoOpenMP): variant_name() is
// "NoOpenMP" and the runtime "none", as in sbvh-NoOpenMP.

namespace {

using sbvh::Triangle;
using sbvh::TriangleSoup;
using glm::vec3;

// ---- procedural scenes ----------------------------------------------------------------

// A cube [-1, 1]^3 with n x n quads per face, optionally pushed onto the unit sphere. Every
// vertex is a function of its integer lattice point only, so the faces' shared edges and
// corners carry bitwise equal coordinates: the mesh is closed in floating point.
TriangleSoup lattice_cube(int n, bool sphere) {
    const auto point = [&](int i, int j, int k) {
        vec3 p(2.0f * float(i) / float(n) - 1.0f, 2.0f * float(j) / float(n) - 1.0f, 2.0f * float(k) / float(n) - 1.0f);
        return sphere ? glm::normalize(p) : p;
    };
    TriangleSoup soup;
    // Face axis a at side s (0 or n); the other two axes run over the lattice.
    for (int a = 0; a < 3; ++a) {
        for (int s : {0, n}) {
            for (int u = 0; u < n; ++u) {
                for (int v = 0; v < n; ++v) {
                    const auto at = [&](int du, int dv) {
                        int c[3];
                        c[a] = s;
                        c[(a + 1) % 3] = u + du;
                        c[(a + 2) % 3] = v + dv;
                        return point(c[0], c[1], c[2]);
                    };
                    const vec3 p00 = at(0, 0), p10 = at(1, 0), p01 = at(0, 1), p11 = at(1, 1);
                    // Alternate the diagonal so that edges meet in both orientations.
                    if ((u + v) % 2 == 0) {
                        soup.push_back({{p00, p10, p11}});
                        soup.push_back({{p00, p11, p01}});
                    } else {
                        soup.push_back({{p00, p10, p01}});
                        soup.push_back({{p10, p11, p01}});
                    }
                }
            }
        }
    }
    return soup;
}

// A closed mesh on a floor (touching it at y = -1), so that AO has contact shadows to show.
TriangleSoup on_floor(TriangleSoup soup) {
    const float y = -1.0f, r = 3.0f;
    soup.push_back({{vec3(-r, y, -r), vec3(-r, y, r), vec3(r, y, r)}});
    soup.push_back({{vec3(-r, y, -r), vec3(r, y, r), vec3(r, y, -r)}});
    return soup;
}

void add_box(TriangleSoup& soup, vec3 lo, vec3 hi) {
    const vec3 c[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {lo.x, hi.y, lo.z}, {hi.x, hi.y, lo.z},
                       {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {lo.x, hi.y, hi.z}, {hi.x, hi.y, hi.z}};
    const int quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
    for (const auto& q : quads) {
        soup.push_back({{c[q[0]], c[q[1]], c[q[2]]}});
        soup.push_back({{c[q[0]], c[q[2]], c[q[3]]}});
    }
}

// A closed room with a few boxes on the floor: lots of axis-aligned (flat-box) geometry and
// contact edges, seen from inside.
TriangleSoup box_room() {
    TriangleSoup soup;
    add_box(soup, vec3(-2, 0, -2), vec3(2, 2.5f, 2));
    add_box(soup, vec3(-1.2f, 0, -0.8f), vec3(-0.4f, 0.8f, 0.0f));
    add_box(soup, vec3(0.3f, 0, 0.2f), vec3(1.1f, 1.4f, 0.9f));
    add_box(soup, vec3(-0.3f, 0, 0.8f), vec3(0.2f, 0.3f, 1.3f));
    return soup;
}

TriangleSoup random_triangles(int count, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> pos(-1.0f, 1.0f), size(0.02f, 0.3f);
    TriangleSoup soup;
    for (int i = 0; i < count; ++i) {
        const vec3 c(pos(rng), pos(rng), pos(rng));
        const float s = size(rng);
        soup.push_back({{c + s * vec3(pos(rng), pos(rng), pos(rng)), c + s * vec3(pos(rng), pos(rng), pos(rng)),
                         c + s * vec3(pos(rng), pos(rng), pos(rng))}});
    }
    return soup;
}

// ---- helpers --------------------------------------------------------------------------

struct Built {
    TriangleSoup soup;
    sbvh::Tree tree;
    rt::GpuBvh bvh;
};

Built build(TriangleSoup soup) {
    Built b;
    b.soup = std::move(soup);
    b.tree = sbvh::build(b.soup, sbvh::BuildParams{});
    b.bvh = rt::make_gpu_bvh(b.tree, b.soup);
    return b;
}

// The same tree with its nodes renumbered (root kept at 0), children swapped at random and
// each leaf's references shuffled: what a parallel variant's nondeterministic order can do.
sbvh::Tree renumbered(const sbvh::Tree& t, uint32_t seed) {
    std::mt19937 rng(seed);
    std::vector<uint32_t> perm(t.nodes.size());
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin() + 1, perm.end(), rng);  // perm[old] = new
    sbvh::Tree out;
    out.nodes.resize(t.nodes.size());
    out.references = t.references;
    for (size_t i = 0; i < t.nodes.size(); ++i) {
        sbvh::Node n = t.nodes[i];
        if (n.is_leaf()) {
            std::shuffle(out.references.begin() + n.a, out.references.begin() + n.a + n.count, rng);
        } else {
            n.a = perm[n.a];
            n.b = perm[n.b];
            if (rng() & 1) std::swap(n.a, n.b);
        }
        out.nodes[perm[i]] = n;
    }
    return out;
}

rt::CameraRays camera_for(const TriangleSoup& soup, int w, int h) {
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(soup));
    return rt::camera_rays(rt::framed_camera(f, float(w) / float(h), "test scene"), w, h);
}

rt::AoParams params_for(const TriangleSoup& soup, int w, int h, int spp) {
    rt::AoParams p = rt::framed_ao_params(rt::frame_scene(rt::scene_bounds(soup)), w, h, spp, 0.0, "test scene");
    p.seed = 7;
    return p;
}

// nullptr with the reason in `why` when there is no OpenCL device to test on.
std::unique_ptr<rt::OpenClRenderer> open_cl(std::string& why) {
    if (rt::list_cl_devices().empty()) {
        why = "no OpenCL platform/device installed (install pocl-opencl-icd to run the OpenCL tests)";
        return nullptr;
    }
    return std::make_unique<rt::OpenClRenderer>(0);
}

#define REQUIRE_OPENCL(var)                          \
    std::string why_##var;                           \
    auto var = open_cl(why_##var);                   \
    if (!var) GTEST_SKIP() << why_##var

// Tolerance of the OpenCL image against the CPU reference. Both evaluate the same float
// operations in the same order without contraction (ao.cl: FP_CONTRACT OFF and correctly
// rounded / and sqrt), and the sampling uses no transcendental functions, so the images are
// expected to be bitwise equal; the margin only absorbs a device whose arithmetic differs in
// the last bit somewhere, which could flip a ray grazing an edge: >= 99.9% of pixels equal,
// mean absolute difference <= 1e-4 (one AO sample of 16 in one pixel of 64x64 is 1.5e-5).
void expect_images_match(const rt::AoImage& cl, const rt::AoImage& cpu, const std::string& what) {
    ASSERT_EQ(cl.pixels.size(), cpu.pixels.size()) << what;
    size_t equal = 0;
    double diff = 0;
    for (size_t i = 0; i < cl.pixels.size(); ++i) {
        equal += cl.pixels[i] == cpu.pixels[i];
        diff += std::fabs(double(cl.pixels[i]) - double(cpu.pixels[i]));
    }
    const double n = double(cl.pixels.size());
    EXPECT_GE(double(equal) / n, 0.999) << what << ": " << (cl.pixels.size() - equal) << " pixels differ";
    EXPECT_LE(diff / n, 1e-4) << what;
    EXPECT_NEAR(double(cl.primary_hits), double(cpu.primary_hits), 0.001 * n) << what;
    if (equal != cl.pixels.size())
        std::printf("[ note     ] %s: %zu of %zu pixels differ, mean |diff| %.3g\n", what.c_str(),
                    cl.pixels.size() - equal, cl.pixels.size(), diff / n);
}

// ---- tests without OpenCL -------------------------------------------------------------

TEST(GpuBvh, FlattensEveryReferenceOnce) {
    const Built b = build(lattice_cube(6, true));
    EXPECT_EQ(b.bvh.triangles.size(), b.tree.references.size());
    size_t in_leaves = 0;
    for (const rt::GpuLeaf& l : b.bvh.leaves) in_leaves += l.count;
    EXPECT_EQ(in_leaves, b.tree.references.size());
    EXPECT_GE(b.bvh.depth, 2u);
    for (const rt::GpuNode& n : b.bvh.nodes) {
        for (int32_t c : {n.child0, n.child1}) {
            if (c >= 0) {
                EXPECT_LT(size_t(c), b.bvh.nodes.size());
            } else {
                EXPECT_LT(size_t(~c), b.bvh.leaves.size());
            }
        }
    }
}

TEST(GpuBvh, RejectsInvalidTrees) {
    Built b = build(lattice_cube(3, false));
    sbvh::Tree bad = b.tree;
    bad.nodes[0].a = uint32_t(bad.nodes.size());  // child out of range
    EXPECT_THROW(rt::make_gpu_bvh(bad, b.soup), std::runtime_error);
    bad = b.tree;
    bad.nodes[0].b = bad.nodes[0].a;  // a node reached twice
    EXPECT_THROW(rt::make_gpu_bvh(bad, b.soup), std::runtime_error);
    bad = b.tree;
    bad.references[0] = uint32_t(b.soup.size());  // a triangle that does not exist
    EXPECT_THROW(rt::make_gpu_bvh(bad, b.soup), std::runtime_error);
}

TEST(GpuBvh, EmptyAndSingleLeafTreesRender) {
    // No triangles: every pixel is background, only primary rays traced.
    const rt::GpuBvh empty = rt::make_gpu_bvh(sbvh::Tree{}, TriangleSoup{});
    rt::AoParams p;
    p.width = p.height = 8;
    p.background = 0.25f;
    const rt::AoImage img = rt::render_cpu(empty, rt::camera_rays(rt::Camera{}, 8, 8), p, 1);
    EXPECT_EQ(img.primary_hits, 0u);
    EXPECT_EQ(img.rays, 64u);
    for (float v : img.pixels) EXPECT_EQ(v, 0.25f);
    // A root that is a leaf.
    TriangleSoup one{{{vec3(-1, -1, 0), vec3(1, -1, 0), vec3(0, 1, 0)}}};
    sbvh::Tree leaf;
    leaf.nodes.push_back({one[0].bounds(), 0, 0, 1});
    leaf.references = {0};
    const rt::GpuBvh lb = rt::make_gpu_bvh(leaf, one);
    const rt::RayHit h = rt::closest_hit(lb, sbvh::Ray{vec3(0, 0, 5), vec3(0, 0, -1), 0.0f, 100.0f});
    EXPECT_TRUE(h.hit);
    EXPECT_FLOAT_EQ(h.t, 5.0f);
}

// ---- framing: scenes of any size -------------------------------------------------------

TriangleSoup scaled_soup(const TriangleSoup& soup, int e) {
    TriangleSoup out = soup;
    for (Triangle& t : out)
        for (vec3& v : t.v) v = vec3(std::ldexp(v.x, e), std::ldexp(v.y, e), std::ldexp(v.z, e));
    return out;
}

// The whole automatic path of `sbvh render`: frame, flatten, scale, camera, radius, render.
rt::AoImage framed_render(const TriangleSoup& soup, int w, int h, int spp) {
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(soup));
    const rt::GpuBvh bvh = rt::make_gpu_bvh(sbvh::build(soup, sbvh::BuildParams{}), soup, f.scale_exp);
    rt::AoParams p = rt::framed_ao_params(f, w, h, spp, 0.0, "scene");
    p.seed = 3;
    return rt::render_cpu(bvh, rt::camera_rays(rt::framed_camera(f, float(w) / float(h), "scene"), w, h), p, 2);
}

TEST(Framing, UnitScenesAreNotScaled) {
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(on_floor(lattice_cube(4, true))));
    EXPECT_EQ(f.scale_exp, 0);
    EXPECT_NEAR(f.diagonal, std::sqrt(76.0), 1e-5);
}

// Scaling by 2^e is exact and every step of the render commutes with it, so a scene scaled
// up to near FLT_MAX or down to 1e-30 gives the unit scene's image bit for bit.
TEST(Framing, PowerOfTwoScaledScenesGiveTheSameImage) {
    const TriangleSoup unit = on_floor(lattice_cube(4, true));
    const rt::AoImage ref = framed_render(unit, 24, 16, 8);
    ASSERT_GT(ref.primary_hits, 40u);  // of 384 pixels: the sphere and the floor around it
    for (int e : {40, 100, 124, -40, -100}) {
        const rt::AoImage img = framed_render(scaled_soup(unit, e), 24, 16, 8);
        EXPECT_EQ(img.primary_hits, ref.primary_hits) << "2^" << e;
        EXPECT_EQ(img.pixels, ref.pixels) << "2^" << e;
    }
}

TEST(Framing, ExtremeScenesAreFramed) {
    // A sphere of radius 1e38 (near FLT_MAX) and one of radius 1e-39 (subnormal coordinates):
    // not a power-of-two scaling (and subnormals keep only ~20 bits), so the same framing and
    // about the same silhouette as the unit sphere, not the same pixels.
    const uint64_t unit = framed_render(lattice_cube(4, true), 16, 16, 4).primary_hits;
    ASSERT_GT(unit, 32u);
    for (const float radius : {1e38f, 1e-39f}) {
        TriangleSoup soup = lattice_cube(4, true);
        for (Triangle& t : soup)
            for (vec3& v : t.v) v *= radius;
        const rt::Framing f = rt::frame_scene(rt::scene_bounds(soup));
        EXPECT_NE(f.scale_exp, 0) << radius;
        const rt::AoImage img = framed_render(soup, 16, 16, 4);
        EXPECT_GE(double(img.primary_hits), 0.9 * double(unit)) << radius;
        EXPECT_LE(double(img.primary_hits), 1.1 * double(unit)) << radius;
    }
}

TEST(Framing, NothingToFrameIsAnErrorNamingTheExtent) {
    TriangleSoup point;  // every vertex at one point far from the origin
    for (int i = 0; i < 10; ++i) point.push_back({{vec3(1e7f), vec3(1e7f), vec3(1e7f)}});
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(point));
    EXPECT_EQ(f.diagonal, 0.0);
    for (const auto& call : std::vector<std::function<void()>>{
             [&] { rt::framed_camera(f, 1.0f, "point.glb"); },
             [&] { rt::framed_ao_params(f, 8, 8, 1, 0.0, "point.glb"); }}) {
        try {
            call();
            ADD_FAILURE() << "accepted a scene of zero extent";
        } catch (const std::runtime_error& e) {
            const std::string m = e.what();
            EXPECT_NE(m.find("point.glb"), std::string::npos) << m;
            EXPECT_NE(m.find("one point"), std::string::npos) << m;
            EXPECT_NE(m.find("1e+07"), std::string::npos) << m;
        }
    }
    EXPECT_EQ(rt::framed_ao_params(f, 8, 8, 1, 2.0, "point.glb").radius, 2.0f);  // a given radius is fine
    EXPECT_THROW(rt::framed_camera(rt::frame_scene(sbvh::Bounds{}), 1.0f, "empty.glb"), std::runtime_error);
    rt::Camera nan_eye;
    nan_eye.eye.x = std::nanf("");
    EXPECT_THROW(rt::camera_rays(nan_eye, 8, 8), std::runtime_error);
}

TEST(Render, RejectsBadParameters) {
    rt::AoParams p;
    EXPECT_NO_THROW(rt::validate(p));
    p.width = 0;
    EXPECT_THROW(rt::validate(p), std::runtime_error);
    p = rt::AoParams{};
    p.spp = 0;
    EXPECT_THROW(rt::validate(p), std::runtime_error);
    p = rt::AoParams{};
    p.radius = -1.0f;
    EXPECT_THROW(rt::validate(p), std::runtime_error);
    p.radius = 0.0f;
    EXPECT_THROW(rt::validate(p), std::runtime_error);
    p.radius = std::nanf("");
    EXPECT_THROW(rt::validate(p), std::runtime_error);

    int w = 0, h = 0;
    EXPECT_NO_THROW(app::parse_image_size("640x480", w, h));
    EXPECT_EQ(w, 640);
    EXPECT_EQ(h, 480);
    for (const char* bad : {"0x64", "64x0", "64", "x64", "-4x4", "4x4x4", "abc", ""})
        EXPECT_THROW(app::parse_image_size(bad, w, h), std::runtime_error) << bad;

    EXPECT_NO_THROW(rt::parse_camera("0,1,5,0,0,0,40"));
    for (const char* bad : {"0,1,5,0,0,0", "0,0,0,0,0,0,40", "0,1,5,0,0,0,0", "0,1,5,0,0,0,180", "a,1,5,0,0,0,40"})
        EXPECT_THROW(rt::parse_camera(bad), std::runtime_error) << bad;
}

TEST(Render, SamplingIsReproducibleAndCosineWeighted) {
    // Mean cos(theta) of a cosine-weighted hemisphere is 2/3; the stream is a pure function
    // of (pixel, sample, seed).
    const vec3 n = glm::normalize(vec3(0.3f, -0.5f, 0.8f));
    double mean_cos = 0;
    const int count = 200000;
    for (int i = 0; i < count; ++i) {
        uint32_t s1 = rt::sample_state(uint32_t(i), 3, 11), s2 = rt::sample_state(uint32_t(i), 3, 11);
        const vec3 d = rt::cosine_direction(n, &s1);
        ASSERT_EQ(d, rt::cosine_direction(n, &s2));
        ASSERT_NEAR(glm::length(d), 1.0f, 1e-5f);
        mean_cos += glm::dot(d, n);
    }
    EXPECT_NEAR(mean_cos / count, 2.0 / 3.0, 0.003);
}

// Rays from inside a closed mesh towards its vertices and points along its edges: the
// watertight test with the conservative box test must let none through.
std::vector<sbvh::Ray> rays_at_edges_and_vertices(const TriangleSoup& soup, vec3 org) {
    std::vector<sbvh::Ray> rays;
    for (const Triangle& t : soup) {
        for (int e = 0; e < 3; ++e) {
            const vec3 a = t.v[e], b = t.v[(e + 1) % 3];
            for (float f : {0.0f, 0.5f, 0.25f, 1.0f / 3.0f}) {
                const vec3 p = a + f * (b - a);
                rays.push_back({org, p - org, 0.0f, std::numeric_limits<float>::infinity()});
            }
        }
    }
    return rays;
}

TEST(CpuReference, ClosedMeshesHaveNoLeaksAtEdgesAndVertices) {
    for (const bool sphere : {true, false}) {
        const Built b = build(lattice_cube(8, sphere));
        for (const vec3 org : {vec3(0.0f), vec3(0.013f, -0.021f, 0.034f)}) {
            size_t missed = 0;
            const std::vector<sbvh::Ray> rays = rays_at_edges_and_vertices(b.soup, org);
            for (const sbvh::Ray& r : rays) missed += !rt::closest_hit(b.bvh, r).hit;
            EXPECT_EQ(missed, 0u) << (sphere ? "sphere" : "cube") << " of " << rays.size() << " rays";
        }
    }
}

// ---- OpenCL ---------------------------------------------------------------------------

TEST(OpenCl, DevicesAreListed) {
    const std::vector<rt::ClDeviceInfo> devices = rt::list_cl_devices();
    if (devices.empty()) GTEST_SKIP() << "no OpenCL platform/device installed";
    for (size_t i = 0; i < devices.size(); ++i) {
        EXPECT_EQ(devices[i].index, int(i));
        EXPECT_FALSE(devices[i].platform.empty());
        EXPECT_FALSE(devices[i].device.empty());
    }
}

TEST(OpenCl, RejectsBadDeviceAndMissingKernel) {
    const std::vector<rt::ClDeviceInfo> devices = rt::list_cl_devices();
    if (devices.empty()) GTEST_SKIP() << "no OpenCL platform/device installed";
    EXPECT_THROW(rt::OpenClRenderer(int(devices.size())), std::runtime_error);
    EXPECT_THROW(rt::OpenClRenderer(-1), std::runtime_error);
    try {
        rt::OpenClRenderer r(0, "/nonexistent/kernels/ao.cl");
        ADD_FAILURE() << "a missing kernel file was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/kernels/ao.cl"), std::string::npos) << e.what();
    }
    // SBVH_KERNEL_DIR, once set, is the only place looked at.
    const char* old = std::getenv("SBVH_KERNEL_DIR");
    const std::string saved = old ? old : "";
    setenv("SBVH_KERNEL_DIR", "/nonexistent-kernel-dir", 1);
    try {
        rt::find_kernel_file();
        ADD_FAILURE() << "a missing SBVH_KERNEL_DIR was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent-kernel-dir/ao.cl"), std::string::npos) << e.what();
    }
    if (old) setenv("SBVH_KERNEL_DIR", saved.c_str(), 1); else unsetenv("SBVH_KERNEL_DIR");
    // The header ao.cl includes is read from beside it.
    const std::filesystem::path lone = std::filesystem::path(SBVH_TEST_TMP) / "lone-kernel";
    std::filesystem::create_directories(lone);
    std::filesystem::copy_file(rt::find_kernel_file(), lone / "ao.cl", std::filesystem::copy_options::overwrite_existing);
    try {
        rt::OpenClRenderer r(0, (lone / "ao.cl").string());
        ADD_FAILURE() << "a kernel without its header was accepted";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find((lone / "ao_common.h").string()), std::string::npos) << e.what();
    }
    rt::OpenClRenderer r(0);
    rt::AoParams p;
    p.spp = 0;
    r.upload(rt::make_gpu_bvh(sbvh::Tree{}, TriangleSoup{}));
    EXPECT_THROW(r.render(rt::camera_rays(rt::Camera{}, 4, 4), p), std::runtime_error);
}

uint32_t float_bits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
}

// The kernel's trace through its packet traversal against rt::closest_hit / rt::occluded:
// the same hit or miss for every ray, and for closest hits the same triangle and the same t,
// bit for bit. Names the first few rays that differ.
size_t count_disagreements(rt::OpenClRenderer& cl, const rt::GpuBvh& bvh, const std::vector<sbvh::Ray>& rays,
                           bool any_hit, const std::string& what) {
    const std::vector<rt::RayHit> got = cl.trace(rays, any_hit);
    size_t differ = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        rt::RayHit ref;
        if (any_hit) {
            ref.hit = rt::occluded(bvh, rays[i]);
        } else {
            ref = rt::closest_hit(bvh, rays[i]);
        }
        const bool same = ref.hit == got[i].hit &&
                          (any_hit || !ref.hit ||
                           (ref.triangle == got[i].triangle && float_bits(ref.t) == float_bits(got[i].t)));
        if (same) continue;
        const auto describe = [&](const rt::RayHit& r) {
            std::ostringstream out;
            out << (r.hit ? "hit" : "miss");
            if (r.hit && !any_hit) out << " triangle " << r.triangle << " t " << std::hexfloat << r.t;
            return out.str();
        };
        if (++differ <= 5)
            ADD_FAILURE() << what << ", ray " << i << ": CPU " << describe(ref) << ", OpenCL " << describe(got[i]);
    }
    return differ;
}

TEST(OpenCl, ClosedMeshesHaveNoLeaksAtEdgesAndVertices) {
    REQUIRE_OPENCL(cl);
    for (const bool sphere : {true, false}) {
        const Built b = build(lattice_cube(8, sphere));
        cl->upload(b.bvh);
        for (const vec3 org : {vec3(0.0f), vec3(0.013f, -0.021f, 0.034f)}) {
            const std::vector<sbvh::Ray> rays = rays_at_edges_and_vertices(b.soup, org);
            size_t missed = 0, unblocked = 0;
            for (const rt::RayHit& h : cl->trace(rays, false)) missed += !h.hit;
            for (const rt::RayHit& h : cl->trace(rays, true)) unblocked += !h.hit;
            const std::string what = sphere ? "sphere" : "cube";
            EXPECT_EQ(missed, 0u) << what << ", closest hit, of " << rays.size() << " rays";
            EXPECT_EQ(unblocked, 0u) << what << ", any hit, of " << rays.size() << " rays";
            EXPECT_EQ(count_disagreements(*cl, b.bvh, rays, false, what), 0u);
        }
    }
}

struct NamedScene {
    std::string name;
    TriangleSoup soup;
    std::optional<rt::Camera> camera;
};

std::vector<NamedScene> test_scenes() {
    std::vector<NamedScene> s;
    s.push_back({"sphere", on_floor(lattice_cube(12, true)), std::nullopt});
    s.push_back({"cube", on_floor(lattice_cube(5, false)), std::nullopt});
    rt::Camera inside;
    inside.eye = vec3(1.6f, 1.9f, 1.7f);
    inside.target = vec3(-0.3f, 0.3f, -0.2f);
    inside.vfov_deg = 70.0f;
    s.push_back({"box-room", box_room(), inside});
    s.push_back({"random", random_triangles(3000, 5), std::nullopt});
    return s;
}

TEST(OpenCl, MatchesCpuReference) {
    REQUIRE_OPENCL(cl);
    const int w = 64, h = 64;
    for (const NamedScene& s : test_scenes()) {
        const Built b = build(s.soup);
        const rt::CameraRays cam = s.camera ? rt::camera_rays(*s.camera, w, h) : camera_for(b.soup, w, h);
        rt::AoParams p = params_for(b.soup, w, h, 16);
        if (s.name == "box-room") p.radius = 1.0f;
        cl->upload(b.bvh);
        rt::ClTiming timing;
        const rt::AoImage gpu = cl->render(cam, p, &timing);
        const rt::AoImage cpu = rt::render_cpu(b.bvh, cam, p);
        expect_images_match(gpu, cpu, s.name);
        EXPECT_EQ(gpu.rays, uint64_t(w * h) + gpu.primary_hits * 16u);
        EXPECT_GT(gpu.primary_hits, 0u) << s.name;
        EXPECT_GT(timing.kernel_ms, 0.0);
        // Not trivially white or black: AO actually happens somewhere.
        const auto [mn, mx] = std::minmax_element(gpu.pixels.begin(), gpu.pixels.end());
        EXPECT_LT(*mn, *mx) << s.name;
    }
}

TEST(OpenCl, MatchesCpuReferenceOnBunny) {
    const std::string path = std::string(SBVH_SHARED_SCENES) + "/bunny.glb";
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
    REQUIRE_OPENCL(cl);
    const scene::Scene sc = scene::load_gltf(path);
    const Built b = build(sc.triangles);
    const int w = 64, h = 64;
    const rt::CameraRays cam = camera_for(b.soup, w, h);
    const rt::AoParams p = params_for(b.soup, w, h, 8);
    cl->upload(b.bvh);
    expect_images_match(cl->render(cam, p), rt::render_cpu(b.bvh, cam, p), "bunny");
}

TEST(OpenCl, ImageIndependentOfNodeOrder) {
    REQUIRE_OPENCL(cl);
    const int w = 48, h = 48;
    for (const NamedScene& s : test_scenes()) {
        const Built b = build(s.soup);
        const rt::CameraRays cam = s.camera ? rt::camera_rays(*s.camera, w, h) : camera_for(b.soup, w, h);
        rt::AoParams p = params_for(b.soup, w, h, 8);
        if (s.name == "box-room") p.radius = 1.0f;
        cl->upload(b.bvh);
        const rt::AoImage base = cl->render(cam, p);
        const rt::AoImage base_cpu = rt::render_cpu(b.bvh, cam, p);
        for (uint32_t seed : {1u, 2u, 3u}) {
            const sbvh::Tree t = renumbered(b.tree, seed);
            const rt::GpuBvh g = rt::make_gpu_bvh(t, b.soup);
            // Swapped children and shuffled leaves change the layout the kernel walks.
            EXPECT_NE(std::memcmp(g.nodes.data(), b.bvh.nodes.data(), g.nodes.size() * sizeof(rt::GpuNode)), 0);
            cl->upload(g);
            const rt::AoImage img = cl->render(cam, p);
            EXPECT_EQ(img.pixels, base.pixels) << s.name << ", renumbering " << seed;
            EXPECT_EQ(rt::render_cpu(g, cam, p).pixels, base_cpu.pixels) << s.name << ", renumbering " << seed;
        }
    }
}

// A 1x1 image of an axis-aligned camera traces a primary ray whose direction is exactly
// (0, 0, -1): the packets' path for axes without motion (infinite 1 / dir), here also
// along a box's face plane (x = -0.4) and through its edge.
TEST(OpenCl, AxisAlignedRaysMatchCpuReference) {
    REQUIRE_OPENCL(cl);
    const Built b = build(box_room());
    cl->upload(b.bvh);
    rt::AoParams p = params_for(b.soup, 1, 1, 16);
    p.radius = 1.0f;
    for (const vec3 eye : {vec3(0.1f, 1.2f, 1.9f), vec3(-0.4f, 0.4f, 1.9f), vec3(-0.4f, 0.8f, 1.9f), vec3(0.3f, 1.4f, 1.5f)}) {
        rt::Camera c;
        c.eye = eye;
        c.target = eye - vec3(0, 0, 1);
        const rt::CameraRays cam = rt::camera_rays(c, 1, 1);
        ASSERT_EQ(rt::primary_direction(cam, 0, 0), vec3(0, 0, -1));
        const rt::AoImage gpu = cl->render(cam, p), cpu = rt::render_cpu(b.bvh, cam, p);
        EXPECT_EQ(gpu.primary_hits, 1u) << eye.x << " " << eye.y;  // inside a closed room
        EXPECT_EQ(cpu.primary_hits, 1u);
        EXPECT_EQ(gpu.pixels, cpu.pixels) << eye.x << " " << eye.y;
        const sbvh::Ray ray{eye, vec3(0, 0, -1), 0.0f, std::numeric_limits<float>::infinity()};
        EXPECT_TRUE(rt::closest_hit(b.bvh, ray).hit);
        EXPECT_EQ(count_disagreements(*cl, b.bvh, {ray}, false, "axis-aligned"), 0u);
    }
}

// ---- the kernel's traversal against the CPU's, ray by ray ------------------------------

// A scene as `sbvh render` sees it: framed (scaled by a power of two where it must be), its
// camera in render units, its AO parameters.
struct FramedScene {
    std::string name;
    rt::GpuBvh bvh;
    rt::CameraRays camera;
    rt::AoParams params;
};

FramedScene framed_scene(const std::string& name, const TriangleSoup& soup, const std::optional<rt::Camera>& camera,
                         int w, int h, int spp) {
    const rt::Framing f = rt::frame_scene(rt::scene_bounds(soup));
    FramedScene s{name, rt::make_gpu_bvh(sbvh::build(soup, sbvh::BuildParams{}), soup, f.scale_exp), {}, {}};
    const rt::Camera cam =
        camera ? rt::scaled_camera(*camera, f) : rt::framed_camera(f, float(w) / float(h), name);
    s.camera = rt::camera_rays(cam, w, h);
    s.params = rt::framed_ao_params(f, w, h, spp, 0.0, name);
    s.params.seed = 11;
    return s;
}

// The generated scenes of scenes/manifest.json up to 10k triangles (the stiff cases among
// them: copies, degenerate, coplanar, huge, tiny, far, mixed scales, spanning slivers, a single
// triangle), with their cameras, and the renderer tests' own scenes.
std::vector<FramedScene> agreement_scenes(int w, int h, int spp) {
    const std::string manifest = std::string(SBVH_SOURCE_DIR) + "/scenes/manifest.json";
    std::vector<FramedScene> out;
    const nlohmann::json entries = nlohmann::json::parse(std::ifstream(manifest))["scenes"];
    for (const nlohmann::json& e : entries) {
        if (!e.contains("generator") || e["generator"]["triangles"].get<uint64_t>() > 10000) continue;
        const nlohmann::json& g = e["generator"];
        const std::string name = e["name"];
        const TriangleSoup soup = scene::generate(g["kind"], g["seed"], g["triangles"]);
        // tiny's camera (coordinates ~1e-30) is degenerate in scene units; it is framed instead.
        std::optional<rt::Camera> camera;
        try {
            camera = app::manifest_camera(manifest, name + ".glb");
        } catch (const std::runtime_error&) {
        }
        out.push_back(framed_scene(name, soup, camera, w, h, spp));
    }
    for (const NamedScene& s : test_scenes()) out.push_back(framed_scene(s.name, s.soup, s.camera, w, h, spp));
    return out;
}

// Every primary ray of a small image and every AO ray of its hit pixels, as the renderer
// forms them, traced by both traversals with both queries. Consecutive primary rays share
// the camera and go as packets of 8; 12 AO rays a pixel make runs of 8 that share one AO
// origin (a packet) and runs that straddle two pixels (traced as one-lane packets).
TEST(OpenCl, TraversalAgreesWithCpuHitForHit) {
    REQUIRE_OPENCL(cl);
    const int w = 48, h = 32, spp = 12;
    size_t primary_hits = 0, ao_rays = 0, ao_hits = 0;
    for (const FramedScene& s : agreement_scenes(w, h, spp)) {
        cl->upload(s.bvh);
        std::vector<sbvh::Ray> primary, ao;
        rt::NoFetchWatch none;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                primary.push_back(rt::primary_ray(s.camera, x, y));
                const rt::PrimaryHit hit = rt::trace_primary(s.bvh, s.camera, s.params, x, y, none);
                if (!hit.hit) continue;
                ++primary_hits;
                for (int k = 0; k < spp; ++k) ao.push_back(rt::ao_ray(hit, s.params, uint32_t(y * w + x), k));
            }
        ao_rays += ao.size();
        for (const sbvh::Ray& r : ao) ao_hits += rt::occluded(s.bvh, r);
        for (const bool any_hit : {false, true}) {
            const std::string query = any_hit ? "any hit" : "closest hit";
            EXPECT_EQ(count_disagreements(*cl, s.bvh, primary, any_hit, s.name + ", primary rays, " + query), 0u);
            EXPECT_EQ(count_disagreements(*cl, s.bvh, ao, any_hit, s.name + ", AO rays, " + query), 0u);
        }
    }
    // The rays exercise both answers: primary hits, and AO rays blocked and open.
    EXPECT_GT(primary_hits, 1000u);
    EXPECT_GT(ao_hits, ao_rays / 20);
    EXPECT_LT(ao_hits, ao_rays - ao_rays / 20);
    std::printf("[ note     ] %zu primary hits, %zu AO rays, %zu of them blocked\n", primary_hits, ao_rays, ao_hits);
}

TEST(OpenCl, TraceRefusesRaysThatStartPastZero) {
    REQUIRE_OPENCL(cl);
    cl->upload(build(lattice_cube(2, false)).bvh);
    EXPECT_THROW(cl->trace({sbvh::Ray{vec3(0.0f), vec3(0, 0, 1), 0.5f, 10.0f}}, false), std::invalid_argument);
}

TEST(OpenCl, RepeatedRendersAreIdentical) {
    REQUIRE_OPENCL(cl);
    const Built b = build(random_triangles(500, 9));
    cl->upload(b.bvh);
    const rt::CameraRays cam = camera_for(b.soup, 32, 24);
    rt::AoParams p = params_for(b.soup, 32, 24, 4);
    const rt::AoImage a = cl->render(cam, p), c = cl->render(cam, p);
    EXPECT_EQ(a.pixels, c.pixels);
    p.seed = 8;  // another stream gives another (noisy) image
    EXPECT_NE(cl->render(cam, p).pixels, a.pixels);
}

// ---- the command ----------------------------------------------------------------------

class RenderCommand : public ::testing::Test {
protected:
    std::filesystem::path dir = std::filesystem::path(SBVH_TEST_TMP) / "render";
    std::string scene_path;

    void SetUp() override {
        std::filesystem::create_directories(dir);
        scene_path = (dir / "sphere-on-floor.glb").string();
        if (!std::filesystem::exists(scene_path)) scene::write_glb(scene_path, on_floor(lattice_cube(4, true)));
    }

    // Runs `sbvh render ...`; returns 0 on success and non-zero (like main) on any error.
    int run(std::vector<std::string> args) {
        CLI::App cli{"test"};
        cli.require_subcommand(1);
        app::add_render_command(cli);
        args.insert(args.begin(), "sbvh");
        std::vector<const char*> argv;
        for (const std::string& a : args) argv.push_back(a.c_str());
        try {
            cli.parse(int(argv.size()), argv.data());
        } catch (const CLI::ParseError& e) {
            last_error = e.what();
            return e.get_exit_code() == 0 ? 0 : 1;
        } catch (const std::exception& e) {
            last_error = e.what();
            return 1;
        }
        return 0;
    }
    std::string last_error;
};

TEST_F(RenderCommand, RejectsBadArgumentsWithoutOutput) {
    const std::string out = (dir / "bad.exr").string();
    std::filesystem::remove(out);
    const std::vector<std::vector<std::string>> bad = {
        {"--size", "0x64"},      {"--size", "64"},        {"--spp", "0"},       {"--radius", "-1"},
        {"--radius", "0"},       {"--reps", "0"},         {"--device", "9999"}, {"--out", (dir / "x.jpg").string()},
        {"--camera", "1,2,3"},   {"--local-size", "0x8"},
    };
    for (const auto& extra : bad) {
        // Defaults for what the case does not set itself (CLI11 rejects repeated options).
        std::vector<std::string> args = {"render", scene_path, "--quiet"};
        for (const auto& [opt, value] :
             {std::pair<std::string, std::string>{"--size", "8x8"}, {"--spp", "1"}, {"--reps", "1"}, {"--out", out}})
            if (extra[0] != opt) args.insert(args.end(), {opt, value});
        args.insert(args.end(), extra.begin(), extra.end());
        last_error.clear();
        EXPECT_NE(run(args), 0) << extra[0] << " " << extra[1];
        EXPECT_FALSE(std::filesystem::exists(out)) << extra[0] << " " << extra[1];
    }
    EXPECT_NE(run({"render", (dir / "missing.glb").string()}), 0);

    // A missing kernel file: named in the error, no image.
    if (!rt::list_cl_devices().empty()) {
        setenv("SBVH_KERNEL_DIR", "/nonexistent-kernel-dir", 1);
        EXPECT_NE(run({"render", scene_path, "--size", "8x8", "--spp", "1", "--reps", "1", "--out", out, "--quiet"}), 0);
        unsetenv("SBVH_KERNEL_DIR");
        EXPECT_NE(last_error.find("/nonexistent-kernel-dir/ao.cl"), std::string::npos) << last_error;
        EXPECT_FALSE(std::filesystem::exists(out));
    }
}

TEST_F(RenderCommand, WritesImageAndReport) {
    const std::string out = (dir / "sphere.png").string(), json = (dir / "sphere.json").string();
    std::filesystem::remove(out);
    std::filesystem::remove(json);
    const bool have_cl = !rt::list_cl_devices().empty();
    std::vector<std::string> args = {"render", scene_path, "--size", "16x12", "--spp", "2", "--reps", "2",
                                     "--out", out, "--json", json, "--quiet"};
    if (!have_cl) args.push_back("--cpu");
    ASSERT_EQ(run(args), 0) << last_error;
    int w = 0, h = 0;
    const std::vector<float> px = rt::read_image(out, w, h);
    EXPECT_EQ(w, 16);
    EXPECT_EQ(h, 12);
    std::ifstream in(json);
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["width"], 16);
    EXPECT_EQ(j["spp"], 2);
    EXPECT_EQ(j["kernel_ms"].size(), 2u);
    EXPECT_TRUE(j["deterministic"].get<bool>());
    EXPECT_GT(j["rays"].get<uint64_t>(), 16u * 12u);
    EXPECT_EQ(j["variant"], "NoOpenMP");
    EXPECT_EQ(j["runtime"]["name"], "none");
    if (have_cl) {
        EXPECT_FALSE(j["platform"].get<std::string>().empty());
        EXPECT_FALSE(j["driver"].get<std::string>().empty());
    }
}

TEST_F(RenderCommand, TakesTheCameraFromTheManifest) {
    const std::string manifest = (dir / "manifest.json").string(), json = (dir / "manifest-render.json").string();
    {
        std::ofstream out(manifest);
        out << R"({"scenes": [{"name": "other", "path": "x/other.glb", "camera": {"eye": [9, 9, 9], "target": [0, 0, 0]}},
                  {"name": "sphere", "path": "somewhere/sphere-on-floor.glb",
                   "camera": {"eye": [0, 1, 4], "target": [0, 0, 0], "up": [0, 1, 0], "fov_deg": 30}}]})";
    }
    std::vector<std::string> args = {"render", scene_path, "--size", "8x8", "--spp", "1", "--reps", "1",
                                     "--manifest", manifest, "--json", json, "--quiet"};
    if (rt::list_cl_devices().empty()) args.push_back("--cpu");
    ASSERT_EQ(run(args), 0) << last_error;
    const nlohmann::json j = nlohmann::json::parse(std::ifstream(json));
    EXPECT_EQ(j["camera"]["source"], "manifest");
    EXPECT_EQ(j["camera"]["eye"][2].get<float>(), 4.0f);
    EXPECT_EQ(j["camera"]["vfov_deg"].get<float>(), 30.0f);
    // A scene the manifest does not list is an error, not a silent automatic camera.
    const std::string other = (dir / "unlisted.glb").string();
    std::filesystem::copy_file(scene_path, other, std::filesystem::copy_options::overwrite_existing);
    args[1] = other;
    EXPECT_NE(run(args), 0);
    EXPECT_NE(last_error.find("no camera"), std::string::npos) << last_error;
}

// The manifest has one camera format, scenes/manifest.json's; anything else names the file,
// the entry and the key at fault.
TEST_F(RenderCommand, ManifestCamerasHaveOneFormat) {
    const std::string manifest = (dir / "strict-manifest.json").string();
    const auto camera_from = [&](const std::string& text, const std::string& scene) {
        std::ofstream(manifest) << text;
        return app::manifest_camera(manifest, scene);
    };
    const auto error_from = [&](const std::string& text) {
        try {
            camera_from(text, "a/sphere.glb");
        } catch (const std::runtime_error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    // By the path's file name, or by the name as the file's stem; up and fov_deg optional.
    auto cam = camera_from(R"({"scenes": [{"name": "x", "path": "p/sphere.glb", "camera": {"eye": [1, 2, 3], "target": [0, 0, 0]}}]})",
                           "elsewhere/sphere.glb");
    ASSERT_TRUE(cam);
    EXPECT_EQ(cam->eye, glm::vec3(1, 2, 3));
    EXPECT_EQ(cam->vfov_deg, rt::Camera{}.vfov_deg);
    cam = camera_from(R"({"scenes": [{"name": "sphere", "camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "fov_deg": 20}}]})",
                      "sphere.gltf");
    ASSERT_TRUE(cam);
    EXPECT_EQ(cam->vfov_deg, 20.0f);
    // Listed without a camera, or not listed: no camera (the command then says so).
    EXPECT_FALSE(camera_from(R"({"scenes": [{"name": "sphere", "camera": null}]})", "sphere.glb"));
    EXPECT_FALSE(camera_from(R"({"scenes": []})", "sphere.glb"));

    std::string e = error_from(R"({"scenes": [{"name": "o"}, {"name": "sphere", "camera": {"position": [0, 0, 5], "target": [0, 0, 0]}}]})");
    EXPECT_NE(e.find(manifest), std::string::npos) << e;
    EXPECT_NE(e.find("scenes[1].camera has an unknown key \"position\""), std::string::npos) << e;
    e = error_from(R"({"scenes": [{"name": "sphere", "camera": {"eye": [0, 5], "target": [0, 0, 0]}}]})");
    EXPECT_NE(e.find("scenes[0].camera.eye must be [x, y, z]"), std::string::npos) << e;
    e = error_from(R"({"scenes": [{"name": "sphere", "camera": {"eye": [1, 1, 1], "target": [1, 1, 1]}}]})");
    EXPECT_NE(e.find("scenes[0].camera: camera: eye and target coincide"), std::string::npos) << e;
    e = error_from(R"({"scenes": [{"name": "sphere", "camera": [0, 0, 5, 0, 0, 0, 45]}]})");
    EXPECT_NE(e.find("must be an object"), std::string::npos) << e;
    e = error_from(R"([{"name": "sphere"}])");
    EXPECT_NE(e.find("has no \"scenes\" list"), std::string::npos) << e;
    e = error_from("{not json");
    EXPECT_NE(e.find("is not JSON"), std::string::npos) << e;
}

TEST_F(RenderCommand, WarnsWhenNothingIsHit) {
    const std::string json = (dir / "away.json").string();
    std::vector<std::string> args = {"render", scene_path, "--size", "8x8", "--spp", "1", "--reps", "1",
                                     "--camera", "0,0,10,0,0,20,45", "--json", json, "--quiet", "--cpu"};
    ASSERT_EQ(run(args), 0) << last_error;
    const nlohmann::json j = nlohmann::json::parse(std::ifstream(json));
    EXPECT_EQ(j["primary_hits"], 0);
    ASSERT_EQ(j["warnings"].size(), 1u);
    EXPECT_NE(j["warnings"][0].get<std::string>().find("no primary ray"), std::string::npos);
}

TEST_F(RenderCommand, LocalityAndRelayout) {
    const std::string json = (dir / "locality.json").string(), own = (dir / "own.png").string(),
                      dfs = (dir / "dfs.png").string();
    std::vector<std::string> args = {"render", scene_path, "--size", "16x16", "--spp", "4", "--reps", "1",
                                     "--cpu", "--quiet", "--locality", "--relayout", "dfs", "--json", json,
                                     "--out", dfs};
    ASSERT_EQ(run(args), 0) << last_error;
    nlohmann::json j = nlohmann::json::parse(std::ifstream(json));
    ASSERT_TRUE(j.contains("locality"));
    const nlohmann::json& l = j["locality"];
    EXPECT_EQ(l["rays"], j["rays"]);
    EXPECT_GT(l["node_fetches_per_ray"].get<double>(), 1.0);
    EXPECT_GT(l["misses_per_ray"]["gpu"]["l1"].get<double>(), 0.0);
    EXPECT_GE(l["misses_per_ray"]["cpu"]["l1"].get<double>(), l["misses_per_ray"]["cpu"]["l2"].get<double>());
    EXPECT_EQ(l["layout"]["next_is_child_share"].get<double>(), 1.0);
    EXPECT_EQ(j["relayout"]["kind"], "dfs");
    EXPECT_EQ(j["relayout"]["tree_hash"], j["tree_hash"]);
    const std::string dfs_hash = j["image_hash"];
    // The same render in the builder's own order: the same image, bit for bit.
    args = {"render", scene_path, "--size", "16x16", "--spp", "4", "--reps", "1", "--cpu", "--quiet",
            "--json", json, "--out", own};
    ASSERT_EQ(run(args), 0) << last_error;
    j = nlohmann::json::parse(std::ifstream(json));
    EXPECT_EQ(j["image_hash"], dfs_hash);
    EXPECT_EQ(j["relayout"]["kind"], "none");
    EXPECT_FALSE(j.contains("locality"));
    // Cache configurations are checked before any work.
    for (const std::vector<std::string>& bad :
         {std::vector<std::string>{"--cache-config", "x:64:32K:8:1M:16"},  // without --locality
          {"--locality", "--cache-config", "x:60:32K:8:1M:16"},
          {"--locality", "--cache-config", "x:64:32K:8:1M:16", "--cache-config", "x:128:32K:8:1M:16"},
          {"--relayout", "bfs"}}) {
        std::vector<std::string> a = {"render", scene_path, "--size", "8x8", "--cpu", "--quiet"};
        a.insert(a.end(), bad.begin(), bad.end());
        EXPECT_NE(run(a), 0) << bad.back();
    }
}

TEST_F(RenderCommand, ConvergenceLadderAgainstCachedReference) {
    const std::string json = (dir / "conv.json").string(), cache = (dir / "cache").string();
    std::filesystem::remove_all(cache);
    std::vector<std::string> args = {"render", scene_path, "--size", "16x16", "--convergence", "--ref-spp", "64",
                                     "--reps", "1", "--cache-dir", cache, "--json", json, "--quiet"};
    if (rt::list_cl_devices().empty()) args.push_back("--cpu");
    ASSERT_EQ(run(args), 0) << last_error;
    nlohmann::json j = nlohmann::json::parse(std::ifstream(json));
    ASSERT_EQ(j["convergence"].size(), 3u);  // 1, 2, 4: the reference has 16 x the largest
    EXPECT_EQ(j["ladder_max_spp"], 4);
    EXPECT_FALSE(j["reference"]["cached"].get<bool>());
    EXPECT_GT(j["convergence"][0]["rmse"].get<double>(), j["convergence"][2]["rmse"].get<double>());
    // A ladder reaching past ref_spp / 16 would be judged against the reference's own noise.
    std::vector<std::string> too_far = args;
    too_far.insert(too_far.end(), {"--ladder-max-spp", "8"});
    EXPECT_NE(run(too_far), 0);
    EXPECT_NE(last_error.find("reference's own noise"), std::string::npos) << last_error;
    ASSERT_EQ(run(args), 0) << last_error;
    j = nlohmann::json::parse(std::ifstream(json));
    EXPECT_TRUE(j["reference"]["cached"].get<bool>());
}

}  // namespace
