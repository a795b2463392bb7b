// sbvh-embree: Embree as the baseline a user would pick instead of the project's builder
// and renderer (README "The Embree row"). Errors become a message and exit code 1, as sbvh's.
#include "app/commands.h"
#include "tools/embree/commands.h"

#include <embree3/rtcore_config.h>

#include <iostream>

int main(int argc, char** argv) {
    CLI::App cli{"Embree " RTC_VERSION_STRING " beside the Spatial Split BVH builder: rtcBuildBVH and CPU ambient occlusion"};
    cli.require_subcommand(1);
    cli.set_version_flag("--version", [] {
        return std::string("sbvh-embree Embree ") + RTC_VERSION_STRING + " " + app::compiler_description();
    });
    embree_tool::add_build_command(cli);
    embree_tool::add_ao_command(cli);
    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return cli.exit(e);
    } catch (const std::exception& e) {
        std::cerr << "sbvh-embree: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
