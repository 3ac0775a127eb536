#include "binary_swap.hpp"

#include <algorithm>
#include <bit>
#include <utility>

#include "compositing_children.hpp"
#include "tessera/core/config_error.hpp"

namespace tessera::core {

namespace {

// The region a child holds, as a horizontal stripe of the compound. Every
// round halves the stripe across its rows rather than alternating the axis:
// Equalizer's binary-swap configs split so, and a full-width band of rows is
// one contiguous run in the framebuffer and in tessera_composite's images,
// so readback, extract and assemble copy it in one piece. The halves are
// binary fractions, exact in double, and the tiling rule turns them into
// pixels that share their edges.
struct Stripe {
    double bottom = 0, top = 1;

    Viewport viewport() const { return {0, bottom, 1, top - bottom}; }
    double middle() const { return (bottom + top) / 2; }
    // The lower child of a pair keeps the upper half, as 4-window.DB.bs.eqc.
    Stripe kept(bool lower) const {
        return lower ? Stripe{middle(), top} : Stripe{bottom, middle()};
    }
    Stripe sent(bool lower) const {
        return lower ? Stripe{bottom, middle()} : Stripe{middle(), top};
    }
};

// Children 0 .. 2 * folded - 1 pair up for the fold; the others take part
// in the rounds alone. Rank v of the rounds is the child `child(v)`.
class Ranks {
public:
    Ranks(std::size_t children, std::vector<Range> ranges)
        : active_(std::bit_floor(children)),
          folded_(children - active_),
          rounds_(static_cast<std::size_t>(std::countr_zero(active_))),
          ranges_(std::move(ranges)) {}

    std::size_t active() const { return active_; }
    std::size_t rounds() const { return rounds_; }
    bool receives_fold(std::size_t v) const { return v < folded_; }
    std::size_t child(std::size_t v) const { return v < folded_ ? 2 * v : v + folded_; }

    // The data rank v holds after `rounds` rounds (and the fold): the hull
    // of its group's ranges, a run of consecutive children.
    Range group_range(std::size_t v, std::size_t rounds) const {
        const std::size_t first = v >> rounds << rounds;
        const std::size_t last = first + (std::size_t{1} << rounds) - 1;
        const std::size_t from = child(first);
        const std::size_t to = receives_fold(last) ? child(last) + 1 : child(last);
        Range hull = ranges_[from];
        for (std::size_t c = from + 1; c <= to; ++c) {
            hull.start = std::min(hull.start, ranges_[c].start);
            hull.end = std::max(hull.end, ranges_[c].end);
        }
        return hull;
    }

private:
    std::size_t active_;
    std::size_t folded_;
    std::size_t rounds_;
    std::vector<Range> ranges_;
};

}  // namespace

std::string binary_swap_fold(const std::string& path, std::size_t child) {
    return path + ":fold" + std::to_string(child);
}

std::string binary_swap_half(const std::string& path, std::size_t round, std::size_t child) {
    return path + ":round" + std::to_string(round) + "." + std::to_string(child);
}

std::string binary_swap_tile(const std::string& path, std::size_t child) {
    return path + ":tile" + std::to_string(child);
}

std::vector<std::size_t> expand_binary_swap(Compound& parent,
                                            const std::optional<ChannelRef>& channel,
                                            const std::string& path) {
    const std::vector<bool> on_parent_channel =
        children_on_parent_channel(parent, channel, "binary_swap");
    std::vector<Range> ranges;
    for (const Compound& child : parent.children) ranges.push_back(child.range.value_or(Range{}));
    const Ranks ranks(parent.children.size(), std::move(ranges));
    const SourceLocation& where = parent.where;

    std::vector<Frame> parent_inputs;
    std::vector<std::size_t> moved;
    for (std::size_t v = 0; v < ranks.active(); ++v) {
        const std::size_t c = ranks.child(v);
        // What rank v composites, in order, and what it sends after each step.
        std::vector<std::string> received;
        std::vector<Frame> sent;
        if (ranks.receives_fold(v)) {
            Compound& folded = parent.children[c + 1];
            folded.output_frames.push_back(frame_named(binary_swap_fold(path, c + 1), where));
            received.push_back(binary_swap_fold(path, c + 1));
        }
        Stripe stripe;
        for (std::size_t round = 0; round < ranks.rounds(); ++round) {
            const std::size_t bit = std::size_t{1} << round;
            const bool lower = (v & bit) == 0;
            Frame half = frame_named(binary_swap_half(path, round, c), where);
            half.viewport = stripe.sent(lower).viewport();
            sent.push_back(std::move(half));
            received.push_back(binary_swap_half(path, round, ranks.child(v ^ bit)));
            stripe = stripe.kept(lower);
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
        const std::size_t first_send = ranks.receives_fold(v) ? 0 : 1;
        if (first_send == 1 && !sent.empty()) child.output_frames.push_back(sent.front());
        owner.children.push_back(std::move(child));
        // Each step but the last composites on a compound of its own, which
        // reads back the half sent next; the last composites on the owner.
        for (std::size_t step = 0; step + 1 < received.size(); ++step) {
            Compound stage;
            stage.tasks = TaskMask(Task::assemble) | Task::readback;
            stage.range = ranks.group_range(v, step + first_send);
            stage.where = where;
            stage.input_frames.push_back(frame_named(received[step], where));
            stage.output_frames.push_back(sent[step + first_send]);
            owner.children.push_back(std::move(stage));
        }
        std::vector<Frame> last;
        if (!received.empty()) last.push_back(frame_named(received.back(), where));
        if (on_parent_channel[c]) {
            // The parent's own channel holds rank v's tile already.
            parent_inputs.insert(parent_inputs.begin(), last.begin(), last.end());
        } else {
            owner.input_frames = std::move(last);
            Frame tile = frame_named(binary_swap_tile(path, c), where);
            tile.buffers = BufferMask(Buffer::color);
            tile.viewport = stripe.viewport();
            owner.output_frames.push_back(std::move(tile));
            parent_inputs.push_back(frame_named(binary_swap_tile(path, c), where));
        }
        parent.children[c] = std::move(owner);
        moved.push_back(c);
    }
    for (Frame& input : parent_inputs) parent.input_frames.push_back(std::move(input));
    parent.compositing.reset();
    return moved;
}

}  // namespace tessera::core
