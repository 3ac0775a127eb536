#include "tessera/composite/binary_swap.hpp"

#include <bit>
#include <vector>

#include "sort_last.hpp"
#include "tessera/composite/tile_assembly.hpp"

namespace tessera::composite {

namespace {

// Alpha partial composites keep more than 8 bits between rounds.
ColorFormat carried_format(const Image& local, CompositeOp op) {
    if (op == CompositeOp::alpha && local.color_format == ColorFormat::rgba8) {
        return ColorFormat::rgba16f;
    }
    return local.color_format;
}

// `front` has the higher orders: over for alpha, the loser of depth ties.
Image composite_pair(const Image& back, const Image& front, const PixelViewport& region,
                     ColorFormat format, CompositeOp op, int threads) {
    Image out = detail::make_destination(back, region, format, op);
    const CompositeInput inputs[] = {{&back, 0}, {&front, 1}};
    detail::composite_into(op, inputs, out, region, threads);
    return out;
}

// The half of `region` that virtual rank `self` keeps in the round of
// `bit`: the lower half of the pair keeps the lower rows.
PixelViewport kept_band(const PixelViewport& region, int self, int bit) {
    return detail::band(region, (self & bit) == 0 ? 0 : 1, 2);
}

// The band virtual rank `self` holds after every round.
PixelViewport final_band(const PixelViewport& viewport, int self, int active) {
    PixelViewport region = viewport;
    for (int bit = 1; bit < active; bit <<= 1) region = kept_band(region, self, bit);
    return region;
}

}  // namespace

void binary_swap(Communicator& communicator, const Image& local, CompositeOp op, Image& result,
                 int threads) {
    detail::check_local(local, op, "binary_swap");
    const int n = communicator.size();
    const int rank = communicator.rank();
    const int active = static_cast<int>(std::bit_floor(static_cast<unsigned>(n)));
    const int folded = n - active;
    const ColorFormat format = carried_format(local, op);

    const detail::ReturnOfLoans local_returned(communicator, local);
    // Fold: the first `folded` odd ranks lend their image to the rank
    // below and take no further part.
    if (rank < 2 * folded && rank % 2 == 1) {
        communicator.lend(rank - 1, detail::tag_fold, local, local.viewport);
        return;
    }
    const auto rank_of = [folded](int virtual_rank) {
        return virtual_rank < folded ? 2 * virtual_rank : virtual_rank + folded;
    };
    const int self = rank < 2 * folded ? rank / 2 : rank - folded;

    Image current;
    // Destroyed before `current`, so that no way out frees it while a
    // partner reads it.
    const detail::ReturnOfLoans current_returned(communicator, current);
    const Image* held = &local;
    if (rank < 2 * folded) {
        const auto partner = communicator.receive(rank + 1, detail::tag_fold);
        current = composite_pair(local, *partner, local.viewport, format, op, threads);
        held = &current;
    }

    PixelViewport region = local.viewport;
    for (int bit = 1, round = 0; bit < active; bit <<= 1, ++round) {
        const int partner = self ^ bit;
        const bool lower = (self & bit) == 0;
        const PixelViewport low = detail::band(region, 0, 2);
        const PixelViewport high = detail::band(region, 1, 2);
        const PixelViewport keep = kept_band(region, self, bit);
        communicator.lend(rank_of(partner), detail::tag_round + round, *held, lower ? high : low);
        Image next;
        {
            const auto received =
                communicator.receive(rank_of(partner), detail::tag_round + round);
            // The lower half of the pair holds the lower orders.
            next = lower ? composite_pair(*held, *received, keep, format, op, threads)
                         : composite_pair(*received, *held, keep, format, op, threads);
        }
        // The partner's half went back above; its reading of ours ends
        // once it has composited, and then `held` may go.
        communicator.wait_returned(*held);
        current = std::move(next);
        held = &current;
        region = keep;
    }

    Image band = held == &local ? extract_tile(local, region, threads) : std::move(current);
    if (band.color_format != local.color_format) band = convert_color(band, local.color_format);
    if (rank != 0) {
        communicator.send(0, detail::tag_band, std::move(band));
        return;
    }
    detail::reset_result(result, local, local.viewport, op);
    assemble_tile(band, result, threads);
    for (int v = 1; v < active; ++v) {
        const auto received = communicator.receive(rank_of(v), detail::tag_band);
        detail::check_band(*received, final_band(local.viewport, v, active), rank_of(v),
                           "binary_swap");
        assemble_tile(*received, result, threads);
    }
}

}  // namespace tessera::composite
