// The sbvh command's subcommands. Each lives in its own cmd_*.cpp and registers itself on
// the CLI11 app; main.cpp only wires them together.
#pragma once

#include "app/variant_name.h"

#include <CLI/CLI.hpp>

#include <string>

namespace app {

void add_build_command(CLI::App& app);     // cmd_build.cpp: build + report + dump
void add_verify_command(CLI::App& app);    // cmd_verify.cpp: independent tree checks
void add_generate_command(CLI::App& app);  // cmd_generate.cpp: procedural GLB scenes

// What this binary is, for --version and the JSON reports (its runtime: app/runtime.h).
std::string compiler_description();  // report.cpp

}  // namespace app
