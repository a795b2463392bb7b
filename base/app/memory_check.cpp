#include "app/memory_check.h"

#include "util/memory.h"

#include <filesystem>
#include <stdexcept>

namespace app {
namespace {

std::string limit_text(const MemoryLimit& limit) {
    return util::format_bytes(limit.bytes) + " (" +
           (limit.source == "MemAvailable" ? "the memory available now, MemAvailable" : limit.source) + ")";
}

[[noreturn]] void refuse(const std::string& path, const std::string& what, uint64_t need, const MemoryLimit& limit) {
    throw std::runtime_error(path + ": " + what + " need up to " + util::format_bytes(need) + ", more than the limit of " +
                             limit_text(limit) + "; free memory, or set --memory-limit to try anyway");
}

uint64_t soup_bytes(uint64_t triangles) { return triangles * sizeof(sbvh::Triangle); }

}  // namespace

void add_memory_option(CLI::App* cmd, std::string& text) {
    cmd->add_option("--memory-limit", text,
                    "Refuse a scene whose load and build may need more memory: a size (8G, 512M), "
                    "auto (the memory available now) or none")
        ->check(CLI::Validator(
            [](std::string& v) -> std::string {
                return v == "auto" || v == "none" || util::parse_bytes(v) ? "" : "must be a size such as 8G, or auto, or none";
            },
            "SIZE|auto|none"))
        ->capture_default_str();
}

MemoryLimit resolve_memory_limit(const std::string& text) {
    if (text == "none") return {UINT64_MAX, "none"};
    if (text == "auto") {
        const std::optional<uint64_t> available = util::available_memory_bytes();
        return available ? MemoryLimit{*available, "MemAvailable"} : MemoryLimit{UINT64_MAX, "unknown"};
    }
    const std::optional<uint64_t> bytes = util::parse_bytes(text);
    if (!bytes) throw std::invalid_argument("--memory-limit: '" + text + "' is not a size");
    return {*bytes, "--memory-limit"};
}

scene::Scene load_within(const std::string& path, const MemoryLimit& limit, const BuildBytes& build_bytes) {
    std::error_code ec;
    const uint64_t file = std::filesystem::file_size(path, ec);
    if (!ec && 2 * file > limit.bytes) refuse(path, "reading its " + util::format_bytes(file) + " would", 2 * file, limit);

    scene::LoadOptions options;
    options.max_triangles = limit.bytes / sizeof(sbvh::Triangle);
    options.max_triangles_why = "the most whose soup fits in the memory limit of " + limit_text(limit);
    scene::Scene scene = scene::load_gltf(path, options);

    const uint64_t n = scene.triangles.size();
    const uint64_t build = build_bytes ? build_bytes(n) : 0;
    if (soup_bytes(n) + build > limit.bytes)
        refuse(path, "its " + std::to_string(n) + " triangles (" + util::format_bytes(soup_bytes(n)) +
                         ") and their build (" + util::format_bytes(build) + ")",
               soup_bytes(n) + build, limit);
    return scene;
}

nlohmann::json memory_json(const MemoryLimit& limit, uint64_t triangles, const BuildBytes& build_bytes,
                           uint64_t resident_before_build) {
    nlohmann::json j;
    j["limit_bytes"] = limit.bytes == UINT64_MAX ? nlohmann::json() : nlohmann::json(limit.bytes);
    j["limit_source"] = limit.source;
    j["soup_bytes"] = soup_bytes(triangles);
    j["build_bytes_bound"] = build_bytes ? nlohmann::json(build_bytes(triangles)) : nlohmann::json();
    j["resident_before_build_bytes"] = resident_before_build;
    j["peak_resident_bytes"] = util::peak_resident_bytes();
    return j;
}

}  // namespace app
