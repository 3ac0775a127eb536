#include "compositing_children.hpp"

#include <utility>

#include "tessera/core/config_error.hpp"

namespace tessera::core {

Frame frame_named(std::string name, const SourceLocation& where) {
    Frame frame;
    frame.name = std::move(name);
    frame.where = where;
    return frame;
}

std::vector<bool> children_on_parent_channel(const Compound& parent,
                                             const std::optional<ChannelRef>& channel,
                                             std::string_view shorthand) {
    const std::string name = "compositing " + std::string(shorthand);
    const std::size_t n = parent.children.size();
    if (n == 0) throw ConfigError(parent.where, name + " needs child compounds");
    std::vector<bool> on_parent_channel(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Compound& child = parent.children[i];
        if (child.viewport) {
            throw UnsupportedError(child.where, "viewport on a child of " + name);
        }
        on_parent_channel[i] = !child.channel || child.channel == channel;
        for (std::size_t k = 0; k < i; ++k) {
            const bool same = on_parent_channel[i] ? on_parent_channel[k]
                                                   : parent.children[k].channel == child.channel;
            if (same) {
                throw ConfigError(child.where, name + " needs one channel per child: children " +
                                                   std::to_string(k) + " and " + std::to_string(i) +
                                                   " share one");
            }
        }
    }
    return on_parent_channel;
}

}  // namespace tessera::core
