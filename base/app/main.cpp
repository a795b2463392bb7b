// The sbvh command. Compiled once per variant; everything but the builder (base/sbvh) and
// the runtime glue (runtime_none.cpp or omp/runtime_openmp.cpp) is shared code. This file only
// wires the subcommands together and turns errors into messages and exit codes.
#include "app/cmd_render.h"
#include "app/commands.h"
#include "app/runtime.h"

#include <iostream>
#include <new>

int main(int argc, char** argv) {
    // Before anything reports or builds: e.g. nested regions need more than one active level.
    app::configure_runtime(1);
    CLI::App cli{"Spatial Split BVH builder (" + app::variant_name() + "), after Waldemarson & Doggett"};
    cli.require_subcommand(1);
    cli.set_version_flag("--version", [] {
        return "sbvh " + app::variant_name() + " " + app::compiler_description() +
               " runtime " + app::runtime_description().dump();
    });
    app::add_build_command(cli);
    app::add_verify_command(cli);
    app::add_generate_command(cli);
    app::add_render_command(cli);
    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return cli.exit(e);
    } catch (const std::bad_alloc&) {
        // The memory check (app/memory_check.h) should have refused the job before this.
        std::cerr << "sbvh: error: out of memory (an allocation failed; see --memory-limit)\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "sbvh: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
