#include "direct_send.hpp"

#include <set>
#include <utility>
#include <vector>

#include "binary_swap.hpp"
#include "compositing_children.hpp"
#include "tessera/core/config_error.hpp"

namespace tessera::core {

namespace {

Viewport stripe(std::size_t tile, std::size_t tiles) {
    const double start = static_cast<double>(tile) / static_cast<double>(tiles);
    const double end = static_cast<double>(tile + 1) / static_cast<double>(tiles);
    return {0, start, 1, end - start};
}

// Returns the indices of the children that moved under a new compound.
std::vector<std::size_t> expand_here(Compound& parent, const std::optional<ChannelRef>& channel,
                                     const std::string& path) {
    const std::size_t tiles = parent.children.size();
    const std::vector<bool> on_parent_channel =
        children_on_parent_channel(parent, channel, "direct_send");

    std::vector<Frame> parent_inputs;
    std::vector<std::size_t> moved;
    for (std::size_t i = 0; i < tiles; ++i) {
        Compound& child = parent.children[i];
        for (std::size_t j = 0; j < tiles; ++j) {
            if (j == i) continue;
            Frame partial = frame_named(direct_send_tile(path, j, i), parent.where);
            partial.viewport = stripe(j, tiles);
            child.output_frames.push_back(std::move(partial));
        }
        std::vector<Frame> partials;
        for (std::size_t k = 0; k < tiles; ++k) {
            if (k != i) partials.push_back(frame_named(direct_send_tile(path, i, k), parent.where));
        }
        if (on_parent_channel[i]) {
            // The parent's own channel holds tile i already: it composites
            // the partial tiles there, and nothing is read back.
            parent_inputs.insert(parent_inputs.begin(), partials.begin(), partials.end());
            continue;
        }
        Compound owner;
        owner.channel = std::exchange(child.channel, std::nullopt);
        owner.channel_where = child.channel_where;
        owner.eyes = std::exchange(child.eyes, std::nullopt);
        owner.where = child.where;
        owner.input_frames = std::move(partials);
        Frame finished = frame_named(direct_send_tile(path, i), parent.where);
        finished.buffers = BufferMask(Buffer::color);
        finished.viewport = stripe(i, tiles);
        owner.output_frames.push_back(std::move(finished));
        owner.children.push_back(std::move(child));
        child = std::move(owner);
        moved.push_back(i);
        parent_inputs.push_back(frame_named(direct_send_tile(path, i), parent.where));
    }
    for (Frame& input : parent_inputs) parent.input_frames.push_back(std::move(input));
    parent.compositing.reset();
    return moved;
}

}  // namespace

std::string direct_send_tile(const std::string& path, std::size_t tile, std::size_t child) {
    return path + ":tile" + std::to_string(tile) + "." + std::to_string(child);
}

std::string direct_send_tile(const std::string& path, std::size_t tile) {
    return path + ":tile" + std::to_string(tile);
}

void expand_direct_send(Compound& compound, const std::optional<ChannelRef>& channel,
                        const std::string& path, const std::string& planned_path,
                        std::set<std::string>& owners) {
    const std::optional<ChannelRef> own = compound.channel ? compound.channel : channel;
    if (compound.compositing) {
        const std::vector<std::size_t> moved = *compound.compositing == Compositing::binary_swap
                                                   ? expand_binary_swap(compound, own, path)
                                                   : expand_here(compound, own, path);
        for (const std::size_t i : moved) {
            owners.insert(planned_path + "/" + std::to_string(i));
        }
    }
    const bool owner = owners.contains(planned_path);
    for (std::size_t i = 0; i < compound.children.size(); ++i) {
        const std::string index = "/" + std::to_string(i);
        expand_direct_send(compound.children[i], own, owner ? path : path + index,
                           planned_path + index, owners);
    }
}

}  // namespace tessera::core
