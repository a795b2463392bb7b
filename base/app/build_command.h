// `build`: times a builder on one scene and reports the tree it makes. One command for every
// builder, so that options, verification and reports are the same whichever built the tree:
// the sbvh command times its variant of base/sbvh (app/cmd_build.cpp), sbvh-embree times
// Embree's rtcBuildBVH (tools/embree/cmd_build.cpp).
#pragma once

#include "core/build.h"
#include "util/resource_usage.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace app {

// One timed build: the tree, what the builder knows of it (stats; measure_tree fills the
// tree's measures afterwards), the time the report gives as the build's and the resource
// usage over that time, and any further timings of the builder's own, by name.
struct TimedBuild {
    sbvh::Tree tree;
    sbvh::BuildStats stats;
    double ms = 0.0;
    util::UsageDelta usage;
    std::vector<std::pair<std::string, double>> more_ms;
};

// A builder's builds of one scene: made once the scene is loaded, before the first build.
class BuildRun {
public:
    virtual ~BuildRun() = default;
    virtual TimedBuild build() = 0;
    // Report fields of this builder's own, after the builds.
    virtual void report(nlohmann::json& j) const = 0;
    // Lines of its own for the printed summary (each starting with two spaces), or "".
    virtual std::string summary(const sbvh::BuildStats& stats) const = 0;
};

struct BuildBackend {
    std::string variant;                    // the report's "variant"
    std::string help;                       // the subcommand's description
    std::vector<sbvh::Tunable> tunables;    // its options beyond the paper's parameters
    std::vector<std::string> refused;       // options of app/build_options.h it cannot honour
    std::function<std::unique_ptr<BuildRun>(const sbvh::TriangleSoup&, const sbvh::BuildParams&)> start;
    // An upper bound on the bytes a build of this many triangles allocates beyond the soup,
    // for the memory check (app/memory_check.h); empty where the builder does not say.
    std::function<uint64_t(uint64_t, const sbvh::BuildParams&)> memory_bytes;
};

void add_build_command(CLI::App& app, BuildBackend backend);

// The build parameters as the reports give them: the paper's and every tunable's value,
// without the options in `refused`.
nlohmann::json params_json(const sbvh::BuildParams& p, const std::vector<sbvh::Tunable>& tunables,
                           const std::vector<std::string>& refused = {});

}  // namespace app
