// Binary swap: in round k partners 2^k apart exchange (lend) half of
// their current band and composite the half they keep, so each round
// halves the band and the bytes sent. A participant count that is not a power of two
// is folded first, as IceT's bswap does: rank 2i + 1 lends its image to
// rank 2i for the first n - 2^floor(log2 n) pairs, which keeps every group
// a run of consecutive orders.
#pragma once

#include "tessera/composite/schedule.hpp"

namespace tessera::composite {

// See composite_sort_last. Alpha halves travel as rgba16f when the images
// are rgba8, so the rounds add under a quarter of an 8-bit step and only
// the final conversion rounds to 8 bits.
void binary_swap(Communicator& communicator, const Image& local, CompositeOp op, Image& result,
                 int threads = 1);

}  // namespace tessera::composite
