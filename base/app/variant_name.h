// The name of the variant this binary's builder is. Its own header, light on purpose:
// variant_name.cpp is compiled once per variant, so what it includes is compiled once per
// variant too.
#pragma once

#include <string>

namespace app {

std::string variant_name();  // variant_name.cpp, compiled once per variant

}  // namespace app
