// What the two directions of the config message share: the message's
// name for each compositing schedule.
#pragma once

#include <algorithm>
#include <cctype>
#include <string>

#include "tessera/core/sort_last_schedule.hpp"

namespace tessera::core::detail {

// The message spells a schedule COMPOSITING_ and its config name in capitals.
inline std::string message_name(Compositing compositing) {
    std::string name = compositing_name(compositing);
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    return "COMPOSITING_" + name;
}

}  // namespace tessera::core::detail
