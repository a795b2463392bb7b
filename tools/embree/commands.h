// sbvh-embree's subcommands, each in its own cmd_*.cpp like the sbvh command's (base/app).
#pragma once

#include <CLI/CLI.hpp>

namespace embree_tool {

void add_build_command(CLI::App& app);  // cmd_build.cpp: rtcBuildBVH timed, as sbvh build
void add_ao_command(CLI::App& app);     // cmd_ao.cpp: Embree's CPU AO on the renderer's rays

}  // namespace embree_tool
