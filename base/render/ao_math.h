// The per-pixel maths of the AO render in C++: kernels/ao_common.h, the one copy that the
// kernel compiles too, and the primary ray of a CameraRays.
#pragma once

#include "render/camera.h"
#include "render/kernels/ao_common.h"

namespace rt {

inline glm::vec3 primary_direction(const CameraRays& c, int x, int y) {
    return primary_direction(c.corner, c.dx, c.dy, x, y);
}

}  // namespace rt
