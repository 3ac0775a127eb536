#include "tessera/composite/direct_send.hpp"

#include <memory>
#include <stdexcept>
#include <vector>

#include "sort_last.hpp"
#include "tessera/composite/tile_assembly.hpp"

namespace tessera::composite {

void direct_send(Communicator& communicator, const Image& local, CompositeOp op, Image& result,
                 int threads) {
    detail::check_local(local, op, "direct_send");
    // Peers read `local` while `result` is written.
    if (&local == &result) {
        throw std::invalid_argument("direct_send: the result is the participant's own image");
    }
    const int n = communicator.size();
    const int rank = communicator.rank();
    const PixelViewport own = detail::band(local.viewport, rank, n);
    const detail::ReturnOfLoans parts_returned(communicator, local);
    const detail::ReturnOfLoans band_returned(communicator, result);
    for (int peer = 0; peer < n; ++peer) {
        if (peer == rank) continue;
        communicator.lend(peer, detail::tag_part, local, detail::band(local.viewport, peer, n));
    }
    // Rank 0 composites its band in place in the whole result, the others
    // into theirs, which rank 0 then reads.
    detail::reset_result(result, local, rank == 0 ? local.viewport : own, op);
    {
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
            inputs.push_back({part.get(), peer});
        }
        detail::composite_into(op, inputs, result, own, threads);
        // The parts go back to their senders here, before this rank waits
        // for its own.
    }
    if (rank != 0) {
        communicator.lend(0, detail::tag_band, result, own);
        return;
    }
    for (int peer = 1; peer < n; ++peer) {
        const auto band = communicator.receive(peer, detail::tag_band);
        detail::check_band(*band, detail::band(local.viewport, peer, n), peer, "direct_send");
        assemble_tile(*band, result, threads);
    }
}

}  // namespace tessera::composite
