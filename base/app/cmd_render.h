// sbvh render: build the tree with this binary's variant and time the OpenCL
// ambient-occlusion renderer on it (the paper's measure of tree quality).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace app {

void add_render_command(CLI::App& app);

}  // namespace app
