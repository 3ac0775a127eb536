// Writing the `.eqc` text form: canonical Equalizer 1.x text.
#pragma once

#include <string>

#include "tessera/core/config.hpp"

namespace tessera::core {

// Canonical text: one attribute per line, 4-space indentation, numbers in
// the shortest form that reads back to the same double. parse_config of the
// result equals the input (operator==), which is what makes the text form a
// faithful serialization of the model.
std::string print_config(const ConfigFile& file);

}  // namespace tessera::core
