// The planner's name for a resource the config leaves unnamed: its kind and
// its position ("node0", "pipe1", "channel2"). Plans, placements, sessions
// and degraded configs all name resources by this one rule, so that a
// plan's channels find the pipe they were placed on.
#pragma once

#include <cstddef>
#include <string>

namespace tessera::core {

inline std::string default_name(const std::string& name, const char* kind, std::size_t index) {
    return name.empty() ? kind + std::to_string(index) : name;
}

}  // namespace tessera::core
