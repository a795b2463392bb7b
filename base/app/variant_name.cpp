// The variant this binary's builder is, named at compile time from the variant registry
// (patches/series.<Variant>; see base/CMakeLists.txt).
#include "app/variant_name.h"

#ifndef SBVH_VARIANT
#error "SBVH_VARIANT must name the builder variant this file is compiled for"
#endif

namespace app {
std::string variant_name() { return SBVH_VARIANT; }
}  // namespace app
