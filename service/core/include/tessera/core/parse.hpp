// Reading the `.eqc` text form: the paper's form and Equalizer 1.x's.
#pragma once

#include <string_view>

#include "tessera/core/config.hpp"

namespace tessera::core {

// Parses a whole file. Throws ConfigError naming file:line:col on the first
// syntax fault. Parsing does not validate references; see validate.hpp.
ConfigFile parse_config(std::string_view text, std::string_view file_name);

}  // namespace tessera::core
