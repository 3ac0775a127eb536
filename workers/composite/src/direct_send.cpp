#include "tessera/composite/direct_send.hpp"

#include <vector>

#include "sort_last.hpp"
#include "tessera/composite/tile_assembly.hpp"

namespace tessera::composite {

void direct_send(Communicator& communicator, const Image& local, CompositeOp op, Image& result,
                 int threads) {
    detail::check_local(local, op, "direct_send");
    const int n = communicator.size();
    const int rank = communicator.rank();
    for (int peer = 0; peer < n; ++peer) {
        if (peer == rank) continue;
        communicator.send(peer, detail::tag_part,
                          extract_tile(local, detail::band(local.viewport, peer, n), threads));
    }
    std::vector<Image> parts(static_cast<std::size_t>(n));
    std::vector<CompositeInput> inputs;
    inputs.reserve(static_cast<std::size_t>(n));
    for (int peer = 0; peer < n; ++peer) {
        if (peer == rank) {
            inputs.push_back({&local, rank});
            continue;
        }
        parts[static_cast<std::size_t>(peer)] = communicator.receive(peer, detail::tag_part);
        inputs.push_back({&parts[static_cast<std::size_t>(peer)], peer});
    }
    const PixelViewport own = detail::band(local.viewport, rank, n);
    if (rank != 0) {
        Image composite = detail::make_destination(local, own, local.color_format, op);
        detail::composite_into(op, inputs, composite, own, threads);
        communicator.send(0, detail::tag_band, std::move(composite));
        return;
    }
    // Rank 0 composites its band in place in the result.
    detail::reset_result(result, local, op);
    detail::composite_into(op, inputs, result, own, threads);
    for (int peer = 1; peer < n; ++peer) {
        const Image band = communicator.receive(peer, detail::tag_band);
        detail::check_band(band, detail::band(local.viewport, peer, n), peer, "direct_send");
        assemble_tile(band, result, threads);
    }
}

}  // namespace tessera::composite
