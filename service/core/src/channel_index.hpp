// The resource channels of a config, found by name or index, with their
// pixel viewports resolved for one frame request.
#pragma once

#include <string>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {

struct ChannelEntry {
    int index = 0;  // declaration order over all nodes, pipes, windows
    std::string channel;
    std::string node;
    std::string pipe;
    std::string window;
    PixelViewport window_size;     // x, y = 0
    PixelViewport pixel_viewport;  // the channel within its window
    // The window's `planes_color` attribute: the least its draws keep.
    ColorFormat planes_color = ColorFormat::rgba8;
    const Channel* model = nullptr;
};

class ChannelIndex {
public:
    ChannelIndex(const Config& config, const PlanRequest& request);

    const std::vector<ChannelEntry>& entries() const { return entries_; }
    // Throw ConfigError at `where` when no channel matches.
    const ChannelEntry& find(const std::string& name, const SourceLocation& where) const;
    const ChannelEntry& find(const Ref& ref, const SourceLocation& where) const;

private:
    std::vector<ChannelEntry> entries_;
};

}  // namespace tessera::core
