// Equalizer's config attribute `robustness`: whether a config goes on when
// one of its nodes fails. ON (and AUTO, and unset: Equalizer's default) it
// goes on; OFF a failed node fails the config.
#pragma once

#include "tessera/core/config.hpp"

namespace tessera::core {

enum class Robustness { on, off };

// The config's `attributes { robustness ... }`. Throws ConfigError at the
// attribute for a value other than ON, OFF or AUTO.
Robustness robustness(const Config& config);

}  // namespace tessera::core
