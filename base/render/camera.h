// Pinhole camera and the per-pixel primary ray. The host turns the camera into four
// vectors once; the kernel and the CPU reference then form each pixel's direction with the
// same float operations in the same order, so both see bitwise the same rays.
#pragma once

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

// Throws std::runtime_error for a degenerate camera (eye or target not finite, eye == target,
// fov outside (0, 180)). The automatic camera is render/framing.h's framed_camera.
CameraRays camera_rays(const Camera& cam, int width, int height);

// "ex,ey,ez,tx,ty,tz,fov" (up is +y). Throws std::runtime_error on anything else.
Camera parse_camera(const std::string& text);

}  // namespace rt
