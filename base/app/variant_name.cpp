// The variant this binary's builder is, named at compile time from the variant registry
// (patches/series.<Variant>; see CMakeLists.txt).
#include "app/commands.h"

#ifndef SBVH_VARIANT
#error "SBVH_VARIANT must name the builder variant this file is compiled for"
#endif

#ifndef SBVH_VARIANT_DEFAULT
#define SBVH_VARIANT_DEFAULT ""
#endif

namespace app {
std::string variant_name() { return SBVH_VARIANT; }
std::string variant_default_setting() { return SBVH_VARIANT_DEFAULT; }
}  // namespace app
