#include "app/render_camera.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace app {
namespace {

using nlohmann::json;

glm::vec3 vec3_of(const json& j, const std::string& where) {
    if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
        throw std::runtime_error(where + " must be [x, y, z]");
    return {j[0].get<float>(), j[1].get<float>(), j[2].get<float>()};
}

}  // namespace

std::optional<rt::Camera> manifest_camera(const std::string& manifest_path, const std::string& scene_path) {
    std::ifstream in(manifest_path);
    if (!in) throw std::runtime_error("manifest: cannot read " + manifest_path);
    json m;
    try {
        in >> m;
    } catch (const std::exception& e) {
        throw std::runtime_error("manifest: " + manifest_path + " is not JSON: " + e.what());
    }
    if (!m.is_object() || !m.contains("scenes") || !m["scenes"].is_array())
        throw std::runtime_error("manifest: " + manifest_path + " has no \"scenes\" list");

    const std::filesystem::path scene(scene_path);
    const json& scenes = m["scenes"];
    for (size_t i = 0; i < scenes.size(); ++i) {
        const json& e = scenes[i];
        const std::string where = "manifest: " + manifest_path + ": scenes[" + std::to_string(i) + "]";
        if (!e.is_object()) throw std::runtime_error(where + " is not an object");
        const bool by_path = e.contains("path") && e["path"].is_string() &&
                             std::filesystem::path(e["path"].get<std::string>()).filename() == scene.filename();
        const bool by_name = e.contains("name") && e["name"].is_string() && e["name"].get<std::string>() == scene.stem();
        if (!by_path && !by_name) continue;
        if (!e.contains("camera") || e["camera"].is_null()) return std::nullopt;

        const json& c = e["camera"];
        const std::string cw = where + ".camera";
        if (!c.is_object()) throw std::runtime_error(cw + " must be an object {eye, target, up, fov_deg}");
        for (auto it = c.begin(); it != c.end(); ++it)
            if (it.key() != "eye" && it.key() != "target" && it.key() != "up" && it.key() != "fov_deg")
                throw std::runtime_error(cw + " has an unknown key \"" + it.key() + "\" (known: eye, target, up, fov_deg)");
        if (!c.contains("eye") || !c.contains("target")) throw std::runtime_error(cw + " lacks eye or target");
        rt::Camera cam;
        cam.eye = vec3_of(c["eye"], cw + ".eye");
        cam.target = vec3_of(c["target"], cw + ".target");
        if (c.contains("up")) cam.up = vec3_of(c["up"], cw + ".up");
        if (c.contains("fov_deg")) {
            if (!c["fov_deg"].is_number()) throw std::runtime_error(cw + ".fov_deg must be a number");
            cam.vfov_deg = c["fov_deg"].get<float>();
        }
        try {
            rt::camera_rays(cam, 1, 1);  // reject a degenerate camera here, where its entry is known
        } catch (const std::exception& err) {
            throw std::runtime_error(cw + ": " + err.what());
        }
        return cam;
    }
    return std::nullopt;
}

std::optional<rt::Camera> chosen_camera(const std::string& camera, const std::string& manifest,
                                        const std::string& scene_path, std::string& source) {
    if (!camera.empty()) {
        source = "option";
        return rt::parse_camera(camera);
    }
    if (manifest.empty()) return std::nullopt;
    std::optional<rt::Camera> cam = manifest_camera(manifest, scene_path);
    if (!cam)
        throw std::runtime_error("render: no camera for " + std::filesystem::path(scene_path).filename().string() +
                                 " in " + manifest);
    source = "manifest";
    return cam;
}

json scene_point_json(const glm::vec3& v, int scale_exp) {
    return {std::ldexp(double(v.x), -scale_exp), std::ldexp(double(v.y), -scale_exp),
            std::ldexp(double(v.z), -scale_exp)};
}

void parse_image_size(const std::string& text, int& width, int& height) {
    const size_t x = text.find_first_of("xX");
    const auto side = [&](const std::string& s) {
        if (s.empty() || s.size() > 6 || s.find_first_not_of("0123456789") != std::string::npos)
            throw std::runtime_error("render: size '" + text + "' must be WxH with positive integers");
        return std::stoi(s);
    };
    if (x == std::string::npos) throw std::runtime_error("render: size '" + text + "' must be WxH, e.g. 512x512");
    width = side(text.substr(0, x));
    height = side(text.substr(x + 1));
    if (width < 1 || height < 1)
        throw std::runtime_error("render: size '" + text + "' must be WxH with positive integers");
}

}  // namespace app
