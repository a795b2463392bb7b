#include "render/framing.h"

#include "core/intersect.h"

#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace rt {
namespace {

std::string extent_text(const Framing& f) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "bounds [%g, %g, %g] - [%g, %g, %g], diagonal %g", double(f.bounds.lo.x),
                  double(f.bounds.lo.y), double(f.bounds.lo.z), double(f.bounds.hi.x), double(f.bounds.hi.y),
                  double(f.bounds.hi.z), f.diagonal);
    return buf;
}

// A scene with triangles but no extent gives the automatic camera and radius nothing to go by.
std::runtime_error no_extent(const Framing& f, const std::string& scene, const std::string& needs) {
    return std::runtime_error("render: every finite triangle of " + scene + " lies at one point (" + extent_text(f) +
                              "): " + needs);
}

}  // namespace

double Framing::scale() const { return std::ldexp(1.0, scale_exp); }

Framing frame_scene(const sbvh::Bounds& b) {
    Framing f;
    f.bounds = b;
    if (b.is_empty()) return f;
    const double dx = double(b.hi.x) - double(b.lo.x), dy = double(b.hi.y) - double(b.lo.y),
                 dz = double(b.hi.z) - double(b.lo.z);
    f.diagonal = std::sqrt(dx * dx + dy * dy + dz * dz);
    f.scale_exp = sbvh::range_scale_exponent(f.diagonal);  // 0 for a zero diagonal
    return f;
}

Camera framed_camera(const Framing& f, float aspect, const std::string& scene) {
    if (f.bounds.is_empty())
        throw std::runtime_error("render: " + scene +
                                 " has no finite triangle, so there is nothing to frame; give --camera");
    if (!(f.diagonal > 0.0)) throw no_extent(f, scene, "the automatic camera needs an extent; give --camera and --radius");
    Camera cam;
    const double s = f.scale();
    double center[3], radius = 0.5 * f.diagonal * s;
    for (int k = 0; k < 3; ++k) center[k] = 0.5 * (double(f.bounds.lo[k]) + double(f.bounds.hi[k])) * s;
    const double half_v = glm::radians(double(cam.vfov_deg)) * 0.5;
    const double half_h = std::atan(std::tan(half_v) * double(aspect));
    const double distance = radius / std::sin(std::min(half_v, half_h)) * 1.05;  // 5% margin around the sphere
    const double dir[3] = {1.0, 0.6, 1.4};
    const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (int k = 0; k < 3; ++k) {
        cam.target[k] = float(center[k]);
        cam.eye[k] = float(center[k] + dir[k] / len * distance);
    }
    // Far from the origin the eye may round onto the target; camera_rays says so.
    try {
        camera_rays(cam, 1, 1);
    } catch (const std::exception& e) {
        throw std::runtime_error("render: cannot frame " + scene + " (" + extent_text(f) + "): " + e.what());
    }
    return cam;
}

Camera scaled_camera(const Camera& cam, const Framing& f) {
    Camera out = cam;
    for (int k = 0; k < 3; ++k) {
        out.eye[k] = std::ldexp(cam.eye[k], f.scale_exp);
        out.target[k] = std::ldexp(cam.target[k], f.scale_exp);
    }
    try {
        camera_rays(out, 1, 1);
    } catch (const std::exception& e) {
        throw std::runtime_error("render: the camera, scaled by 2^" + std::to_string(f.scale_exp) +
                                 " for this scene (" + extent_text(f) + "), is unusable: " + e.what());
    }
    return out;
}

AoParams framed_ao_params(const Framing& f, int width, int height, int spp, double given_radius,
                          const std::string& scene) {
    AoParams p;
    p.width = width;
    p.height = height;
    p.spp = spp;
    const double diagonal = f.diagonal * f.scale();
    p.eps_floor = float(1e-6 * diagonal);
    if (given_radius > 0.0) {
        p.radius = float(given_radius * f.scale());
        if (!(std::isfinite(p.radius) && p.radius > 0.0f))
            throw std::runtime_error("render: --radius " + std::to_string(given_radius) +
                                     " is out of single precision for " + scene + " (" + extent_text(f) + ")");
    } else if (f.bounds.is_empty()) {
        p.radius = 1.0f;  // nothing to occlude: any radius gives the same image
    } else if (!(f.diagonal > 0.0)) {
        throw no_extent(f, scene, "the automatic AO radius (0.1 x the diagonal) needs an extent; give --radius");
    } else {
        p.radius = float(0.1 * diagonal);
    }
    validate(p);
    return p;
}

}  // namespace rt
