// No pixel is copied to be sent: parts are lent from the participants'
// own images. Each band is composited in steps of a few hundred KiB of
// rows; a participant lends each step's rows to rank 0 as soon as they are
// done, from one of two small buffers it reuses, and rank 0 places them
// between steps of its own band. The rows move through the shared cache
// rather than memory, and the gather runs while the others still
// composite, instead of after them.
#include "tessera/composite/direct_send.hpp"

#include <algorithm>
#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "sort_last.hpp"
#include "tessera/composite/tile_assembly.hpp"

namespace tessera::composite {

namespace {

// Small enough that two buffers and the rows rank 0 reads stay in a
// last-level cache while the inputs stream past; large enough that the
// hand-over per step costs little next to compositing it.
constexpr std::size_t step_bytes = 512 * 1024;

// Steps per band, the same on every rank: they all split one viewport.
int step_count(const Image& local, CompositeOp op, int participants) {
    const std::size_t row_bytes =
        static_cast<std::size_t>(local.viewport.w) *
        (bytes_per_pixel(local.color_format) +
         (op == CompositeOp::depth && local.has_depth() ? sizeof(float) : 0));
    const int band_rows = (local.viewport.h + participants - 1) / participants;
    const auto rows_per_step = static_cast<int>(
        std::max<std::size_t>(1, step_bytes / std::max<std::size_t>(row_bytes, 1)));
    return std::max(1, (band_rows + rows_per_step - 1) / rows_per_step);
}

// Every step composites a part of the band, so a part that does not cover
// the whole band must fail before the first step is lent, not midway with
// rank 0 waiting for the rest.
void check_part(const Image& part, const PixelViewport& own, int peer) {
    if (!own.empty() && !detail::covers(part.viewport, own)) {
        throw std::invalid_argument("direct_send: rank " + std::to_string(peer) + " sent part " +
                                    detail::describe(part.viewport) +
                                    ", which does not cover the band " + detail::describe(own));
    }
}

}  // namespace

void direct_send(Communicator& communicator, const Image& local, CompositeOp op, Image& result,
                 int threads) {
    detail::check_local(local, op, "direct_send");
    if (&local == &result) {
        throw std::invalid_argument("direct_send: the result is the participant's own image");
    }
    const int n = communicator.size();
    const int rank = communicator.rank();
    const PixelViewport own = detail::band(local.viewport, rank, n);
    const int steps = step_count(local, op, n);

    const detail::ReturnOfLoans parts_returned(communicator, local);
    for (int peer = 0; peer < n; ++peer) {
        if (peer == rank) continue;
        communicator.lend(peer, detail::tag_part, local, detail::band(local.viewport, peer, n));
    }
    std::array<Image, 2> buffers;
    const detail::ReturnOfLoans first_returned(communicator, buffers[0]);
    const detail::ReturnOfLoans second_returned(communicator, buffers[1]);

    // Declared after the guards, so that on every way out the parts go back
    // to their senders before this rank waits for its own loans.
    std::vector<std::shared_ptr<const Image>> parts(static_cast<std::size_t>(n));
    std::vector<CompositeInput> inputs;
    inputs.reserve(static_cast<std::size_t>(n));
    for (int peer = 0; peer < n; ++peer) {
        if (peer == rank) {
            inputs.push_back({&local, rank});
            continue;
        }
        auto& part = parts[static_cast<std::size_t>(peer)];
        part = communicator.receive(peer, detail::tag_part);
        check_part(*part, own, peer);
        inputs.push_back({part.get(), peer});
    }

    // Rank 0 composites its band in place in the result.
    if (rank == 0) detail::reset_result(result, local, local.viewport, op);
    for (int step = 0; step < steps; ++step) {
        const PixelViewport rows = detail::band(own, step, steps);
        if (rank != 0) {
            Image& buffer = buffers[static_cast<std::size_t>(step % 2)];
            communicator.wait_returned(buffer);
            detail::reset_result(buffer, local, rows, op);
            detail::composite_into(op, inputs, buffer, rows, threads);
            communicator.lend(0, detail::tag_band, buffer, rows);
            continue;
        }
        detail::composite_into(op, inputs, result, rows, threads);
        for (int peer = 1; peer < n; ++peer) {
            const PixelViewport expected =
                detail::band(detail::band(local.viewport, peer, n), step, steps);
            const auto received = communicator.receive(peer, detail::tag_band);
            detail::check_band(*received, expected, peer, "direct_send");
            assemble_tile(*received, result, threads);
        }
    }
}

}  // namespace tessera::composite
