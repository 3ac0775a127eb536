// Semantic checks of a parsed config: references resolve, frames route,
// fractions lie in [0,1], names are unique, eye passes have a stereo
// destination. Parsing checks the grammar; this checks the meaning.
#pragma once

#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/config_error.hpp"

namespace tessera::core {

// Every fault found, in document order; empty for a valid config.
std::vector<ConfigError> validation_errors(const ConfigFile& file);

// Throws the first of validation_errors(file), if any.
void validate(const ConfigFile& file);

}  // namespace tessera::core
