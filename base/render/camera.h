// Pinhole camera and the per-pixel primary ray. The host turns the camera into four
// vectors once; the kernel and the CPU reference then form each pixel's direction with the
// same float operations in the same order, so both see bitwise the same rays.
#pragma once

#include "core/bounds.h"

#include <glm/vec3.hpp>

#include <string>

namespace rt {

struct Camera {
    glm::vec3 eye{0.0f, 0.0f, 1.0f};
    glm::vec3 target{0.0f};
    glm::vec3 up{0.0f, 1.0f, 0.0f};
    float vfov_deg = 45.0f;
};

// Pixel (x, y), y = 0 the top row: dir = normalize(corner + (x + 0.5) dx + (y + 0.5) dy).
struct CameraRays {
    glm::vec3 origin, corner, dx, dy;
};

// Throws std::runtime_error for a degenerate camera (eye == target, fov outside (0, 180)).
CameraRays camera_rays(const Camera& cam, int width, int height);

// Looks at the centre of `bounds` from direction (1, 0.6, 1.4), far enough that the
// bounding sphere fits both the vertical and the horizontal field of view.
Camera auto_camera(const sbvh::Bounds& bounds, float aspect, float vfov_deg = 45.0f);

// "ex,ey,ez,tx,ty,tz,fov" (up is +y). Throws std::runtime_error on anything else.
Camera parse_camera(const std::string& text);

}  // namespace rt
