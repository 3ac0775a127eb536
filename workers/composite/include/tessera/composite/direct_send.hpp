// Direct send (the paper's sort-last compositing): the viewport is split
// into one band of rows per participant, with the planner's split rule;
// every participant sends each other its part of their band, composites
// its own band from all parts, and sends the band to rank 0.
#pragma once

#include "tessera/composite/schedule.hpp"

namespace tessera::composite {

// See composite_sort_last; the bands composite in one pass over all parts,
// so alpha results equal composite_images bit for bit too. Parts and bands
// are lent (Communicator::lend), not copied, and ranks other than 0 leave
// `result` untouched.
void direct_send(Communicator& communicator, const Image& local, CompositeOp op, Image& result,
                 int threads = 1);

}  // namespace tessera::composite
