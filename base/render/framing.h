// Fitting a scene of any size into the renderer's single precision. The watertight triangle
// test overflows or underflows for scenes far larger or smaller than 1 (core/intersect.h), so
// the renderer works on the scene multiplied by a power of two, which is exact for every
// coordinate (no rounding), leaves the tree and the image unchanged, and brings the scene's
// diagonal near 1. Cameras and radii given in scene units are scaled the same way; the
// automatic camera and AO radius are computed in double from the scaled bounds.
#pragma once

#include "core/bounds.h"
#include "render/ao_types.h"
#include "render/camera.h"

#include <string>

namespace rt {

struct Framing {
    sbvh::Bounds bounds;      // the scene's finite triangles, scene units (empty if none)
    double diagonal = 0.0;    // of `bounds`, in double (no overflow or underflow)
    int scale_exp = 0;        // render units = scene units x 2^scale_exp

    double scale() const;     // 2^scale_exp (may lie beyond float: 2^130 for subnormal scenes)
};

// Scenes whose diagonal lies in [2^-20, 2^20] keep scale 1 (their image is the unscaled
// one, bit for bit); others get sbvh::range_scale_exponent(diagonal) (core/intersect.h).
Framing frame_scene(const sbvh::Bounds& scene_bounds);

// The automatic camera of a framed scene, in render units. Throws std::runtime_error naming
// the scene and its extent when there is nothing to frame: no finite triangle, or all of
// them at one point.
Camera framed_camera(const Framing& f, float aspect, const std::string& scene);

// A camera given in scene units, in render units; throws std::runtime_error when scaling
// makes it degenerate (see camera_rays).
Camera scaled_camera(const Camera& cam, const Framing& f);

// AoParams of a framed scene, in render units: radius `given_radius` (scene units) x scale
// when positive, else 0.1 x the diagonal; offset floor 1e-6 x the diagonal. Throws
// std::runtime_error naming the scene and its extent when the automatic radius has no extent
// to go by (every triangle at one point), or a given radius leaves single precision once
// scaled. A scene without finite triangles gets radius 1: nothing can occlude there.
AoParams framed_ao_params(const Framing& f, int width, int height, int spp, double given_radius,
                          const std::string& scene);

}  // namespace rt
