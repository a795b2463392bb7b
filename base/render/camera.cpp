#include "render/camera.h"

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace rt {

CameraRays camera_rays(const Camera& cam, int width, int height) {
    if (width <= 0 || height <= 0) throw std::runtime_error("camera: image size must be positive");
    if (!(cam.vfov_deg > 0.0f && cam.vfov_deg < 180.0f))
        throw std::runtime_error("camera: vertical field of view must lie in (0, 180) degrees");
    for (int k = 0; k < 3; ++k)
        if (!std::isfinite(cam.eye[k]) || !std::isfinite(cam.target[k]) || !std::isfinite(cam.up[k]))
            throw std::runtime_error("camera: eye, target and up must be finite");
    const glm::vec3 view = cam.target - cam.eye;
    if (!(glm::length(view) > 0.0f)) throw std::runtime_error("camera: eye and target coincide");
    const glm::vec3 forward = glm::normalize(view);
    glm::vec3 right = glm::cross(forward, cam.up);
    if (!(glm::length(right) > 1e-6f)) {
        // Looking along `up`: any perpendicular will do, pick the one from the x axis.
        right = glm::cross(forward, std::fabs(forward.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 0, 1));
    }
    right = glm::normalize(right);
    const glm::vec3 up = glm::cross(right, forward);
    const float tan_half = std::tan(glm::radians(cam.vfov_deg) * 0.5f);
    const float aspect = float(width) / float(height);
    CameraRays r;
    r.origin = cam.eye;
    r.corner = forward - right * (tan_half * aspect) + up * tan_half;
    r.dx = right * (2.0f * tan_half * aspect / float(width));
    r.dy = -up * (2.0f * tan_half / float(height));
    return r;
}

Camera parse_camera(const std::string& text) {
    std::vector<float> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        char* end = nullptr;
        const float x = std::strtof(item.c_str(), &end);
        if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x))
            throw std::runtime_error("camera: '" + item + "' is not a number in '" + text + "'");
        v.push_back(x);
    }
    if (v.size() != 7)
        throw std::runtime_error("camera: expected eye_x,eye_y,eye_z,target_x,target_y,target_z,vfov, got '" +
                                 text + "'");
    Camera cam;
    cam.eye = {v[0], v[1], v[2]};
    cam.target = {v[3], v[4], v[5]};
    cam.vfov_deg = v[6];
    camera_rays(cam, 1, 1);  // reject degenerate cameras here, where the text is known
    return cam;
}

}  // namespace rt
