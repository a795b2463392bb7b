// The memory a command may use, and the checks that a scene's load and build fit in it before
// they allocate: on Linux an allocation too large for the machine does not fail, the process
// is killed once it touches the pages, so "out of memory" has to be foreseen, not caught.
#pragma once

#include "scene/scene.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <string>

namespace app {

struct MemoryLimit {
    uint64_t bytes = UINT64_MAX;  // UINT64_MAX: none
    std::string source;           // "MemAvailable", "--memory-limit", "none" or "unknown"
};

// --memory-limit SIZE|auto|none on `cmd`, its text into `text` (default "auto").
void add_memory_option(CLI::App* cmd, std::string& text);

// The limit the option's text names: "auto" is the memory available now (MemAvailable; no
// limit where the system does not say), "none" none, else a size such as 8G or 512M.
MemoryLimit resolve_memory_limit(const std::string& text);

// The bytes a build of this many triangles allocates beyond the soup; empty where the
// builder does not say (the check then counts the soup alone).
using BuildBytes = std::function<uint64_t(uint64_t triangles)>;

// Loads the scene within the limit: its file, held twice while tinygltf parses it, and its
// soup must fit; a scene that draws more triangles than fit is refused as it is read (a small
// file can draw one large mesh from many nodes). Then its soup and its build together must
// fit. Each refusal is a std::runtime_error that names the file, what it needs and the limit.
scene::Scene load_within(const std::string& path, const MemoryLimit& limit, const BuildBytes& build_bytes);

// The report's "memory": the limit, what the build needs at most, and what the process held
// before the build and at its peak.
nlohmann::json memory_json(const MemoryLimit& limit, uint64_t triangles, const BuildBytes& build_bytes,
                           uint64_t resident_before_build);

}  // namespace app
