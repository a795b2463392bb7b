// sbvh generate KIND --out FILE.glb [--seed S] [--triangles N]: writes a procedural scene.
#include "app/commands.h"
#include "scene/generators.h"
#include "scene/scene.h"

#include <iostream>
#include <memory>
#include <stdexcept>

namespace app {

namespace {
struct GenerateOptions {
    std::string kind;
    std::string out;
    uint64_t seed = 1;
    uint64_t triangles = 0;  // 0: the kind's default
};
}  // namespace

void add_generate_command(CLI::App& app) {
    auto opts = std::make_shared<GenerateOptions>();
    std::string kinds;
    for (const std::string& k : scene::generator_kinds()) kinds += (kinds.empty() ? "" : ", ") + k;
    CLI::App* cmd = app.add_subcommand("generate", "Write a procedural scene as a GLB file");
    cmd->add_option("kind", opts->kind, "Scene kind: " + kinds)->required();
    cmd->add_option("--out", opts->out, "Output .glb path (written atomically)")->required();
    cmd->add_option("--seed", opts->seed, "Random seed")->capture_default_str();
    cmd->add_option("--triangles", opts->triangles, "Target triangle count (0: the kind's default)")
        ->capture_default_str();
    cmd->callback([opts] {
        sbvh::TriangleSoup soup;
        try {
            soup = scene::generate(opts->kind, opts->seed, opts->triangles);
            scene::write_glb(opts->out, soup);
        } catch (const std::exception& e) {
            throw std::runtime_error(std::string("generate: ") + e.what());
        }
        std::cout << "wrote " << soup.size() << " triangles (" << opts->kind << ", seed " << opts->seed
                  << ") to " << opts->out << "\n";
    });
}

}  // namespace app
