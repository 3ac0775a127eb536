#include "compositing.hpp"

#include <algorithm>
#include <string_view>
#include <utility>
#include <vector>

#include "tessera/core/config_error.hpp"
#include "tessera/core/sort_last_schedule.hpp"

namespace tessera::core {

namespace {

// A frame named `name`, placed where the compositing attribute was written.
Frame frame_named(std::string name, const SourceLocation& where) {
    Frame frame;
    frame.name = std::move(name);
    frame.where = where;
    return frame;
}

// Which children of `parent` draw on its own channel `channel`. Refuses, in
// the words of `schedule`, what no schedule can route: no
// children, a child viewport, two children on one channel.
std::vector<bool> children_on_parent_channel(const Compound& parent,
                                             const std::optional<ChannelRef>& channel,
                                             std::string_view schedule) {
    const std::string name = "compositing " + std::string(schedule);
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

// The data range of child c's compounds after each of its steps (the fold,
// then every round): the hull of the ranges composited into it so far.
std::vector<Range> ranges_held(const Participant& p, std::size_t c,
                               const std::vector<Range>& ranges) {
    const auto hull = [&](std::size_t first, std::size_t last) {
        Range out = ranges[first];
        for (std::size_t k = first + 1; k <= last; ++k) {
            out.start = std::min(out.start, ranges[k].start);
            out.end = std::max(out.end, ranges[k].end);
        }
        return out;
    };
    std::vector<Range> out;
    if (p.fold_from) out.push_back(hull(std::min(c, *p.fold_from), std::max(c, *p.fold_from)));
    for (const Round& round : p.rounds) out.push_back(hull(round.first_held, round.last_held));
    return out;
}

std::vector<Frame> frames_named(const std::vector<std::string>& names,
                                const SourceLocation& where) {
    std::vector<Frame> frames;
    for (const std::string& name : names) frames.push_back(frame_named(name, where));
    return frames;
}

// Rewrites `parent`, which carries `compositing`, in place and clears it;
// the compounds below are left to the caller. Returns the indices of the
// children that moved under a new compound.
std::vector<std::size_t> expand_here(Compound& parent, const std::optional<ChannelRef>& channel,
                                     const std::string& path) {
    const Compositing compositing = *parent.compositing;
    const std::vector<bool> on_parent_channel =
        children_on_parent_channel(parent, channel, compositing_name(compositing));
    std::optional<std::size_t> k;
    if (parent.radix) k = static_cast<std::size_t>(*parent.radix);
    const SortLastSchedule schedule = sort_last_schedule(compositing, parent.children.size(), k);
    std::vector<Range> ranges;
    for (const Compound& child : parent.children) ranges.push_back(child.range.value_or(Range{}));
    const SourceLocation& where = parent.where;

    std::vector<Frame> parent_inputs;
    std::vector<std::size_t> moved;
    for (std::size_t c = 0; c < schedule.participants.size(); ++c) {
        const Participant& p = schedule.participants[c];
        if (p.fold_to) {
            parent.children[c].output_frames.push_back(
                frame_named(compositing_fold(path, c), where));
            continue;
        }
        const std::vector<Range> held = ranges_held(p, c, ranges);
        // What child c composites at each step, and what it sends after each round.
        std::vector<std::vector<std::string>> received;
        std::vector<std::vector<Frame>> sent;
        if (p.fold_from) received.push_back({compositing_fold(path, *p.fold_from)});
        for (std::size_t r = 0; r < p.rounds.size(); ++r) {
            const Round& round = p.rounds[r];
            std::vector<Frame>& parts = sent.emplace_back();
            for (const Send& send : round.sends) {
                Frame part = frame_named(compositing_part(path, r, c, send.to), where);
                part.viewport = send.band.viewport();
                parts.push_back(std::move(part));
            }
            std::vector<std::string>& from = received.emplace_back();
            for (const std::size_t peer : round.receives) {
                from.push_back(compositing_part(path, r, peer, c));
            }
        }

        Compound& child = parent.children[c];
        Compound owner;
        owner.channel = std::exchange(child.channel, std::nullopt);
        owner.channel_where = child.channel_where;
        // The rounds composite what the child draws, for the eyes it draws.
        owner.eyes = std::exchange(child.eyes, std::nullopt);
        owner.buffers = std::exchange(child.buffers, std::nullopt);
        owner.where = child.where;
        // Without a fold the child's own image is the first thing sent.
        const std::size_t first_send = p.fold_from ? 0 : 1;
        if (first_send == 1 && !sent.empty()) {
            for (const Frame& part : sent.front()) child.output_frames.push_back(part);
        }
        owner.children.push_back(std::move(child));
        // Each step but the last composites on a compound of its own, which
        // reads back the parts sent next; the last composites on the owner.
        for (std::size_t step = 0; step + 1 < received.size(); ++step) {
            Compound stage;
            stage.tasks = TaskMask(Task::assemble) | Task::readback;
            stage.range = held[step];
            stage.where = where;
            stage.input_frames = frames_named(received[step], where);
            stage.output_frames = sent[step + first_send];
            owner.children.push_back(std::move(stage));
        }
        std::vector<Frame> last;
        if (!received.empty()) last = frames_named(received.back(), where);
        if (on_parent_channel[c]) {
            // The parent's own channel holds child c's tile already.
            parent_inputs.insert(parent_inputs.begin(), last.begin(), last.end());
        } else {
            owner.input_frames = std::move(last);
            Frame tile = frame_named(compositing_tile(path, c), where);
            tile.buffers = BufferMask(Buffer::color);
            tile.viewport = p.tile->viewport();
            owner.output_frames.push_back(std::move(tile));
            parent_inputs.push_back(frame_named(compositing_tile(path, c), where));
        }
        parent.children[c] = std::move(owner);
        moved.push_back(c);
    }
    for (Frame& input : parent_inputs) parent.input_frames.push_back(std::move(input));
    parent.compositing.reset();
    parent.radix.reset();
    return moved;
}

}  // namespace

std::string compositing_fold(const std::string& path, std::size_t from) {
    return path + ":fold" + std::to_string(from);
}

std::string compositing_part(const std::string& path, std::size_t round, std::size_t from,
                             std::size_t to) {
    return path + ":round" + std::to_string(round) + "." + std::to_string(from) + "." +
           std::to_string(to);
}

std::string compositing_tile(const std::string& path, std::size_t child) {
    return path + ":tile" + std::to_string(child);
}

void expand_compositing(Compound& compound, const std::optional<ChannelRef>& channel,
                        const std::string& path, const std::string& planned_path,
                        std::set<std::string>& owners) {
    const std::optional<ChannelRef> own = compound.channel ? compound.channel : channel;
    if (compound.compositing) {
        for (const std::size_t i : expand_here(compound, own, path)) {
            owners.insert(planned_path + "/" + std::to_string(i));
        }
    } else if (compound.radix) {
        throw ConfigError(compound.where, "radix without compositing radix_k");
    }
    const bool owner = owners.contains(planned_path);
    for (std::size_t i = 0; i < compound.children.size(); ++i) {
        const std::string index = "/" + std::to_string(i);
        expand_compositing(compound.children[i], own, owner ? path : path + index,
                           planned_path + index, owners);
    }
}

}  // namespace tessera::core
