// Walking a sparse image's runs row by row, shared by the conversions and
// the sparse kernels.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "tessera/composite/sparse_image.hpp"

namespace tessera::composite::detail {

// Calls segment(y, x0, x1, active, index) for each piece of a run that
// lies on one row of the region of interest, in order; x and y relative to
// the viewport, index the first pixel's place among the active pixels
// (for inactive pieces, the number of active pixels before them). The
// runs are trusted to cover the region (validate() checks that).
template <typename Segment>
void for_each_segment(const SparseImage& image, Segment&& segment) {
    const PixelViewport& roi = image.roi;
    if (roi.empty()) return;
    const auto width = static_cast<std::uint64_t>(roi.w);
    std::uint64_t pixel = 0;
    std::size_t index = 0;
    auto piece = [&](std::uint64_t count, bool active) {
        while (count > 0) {
            const std::uint64_t column = pixel % width;
            const std::uint64_t take = std::min(count, width - column);
            const int y = roi.y + static_cast<int>(pixel / width);
            const int x0 = roi.x + static_cast<int>(column);
            segment(y, x0, x0 + static_cast<int>(take), active, index);
            if (active) index += static_cast<std::size_t>(take);
            pixel += take;
            count -= take;
        }
    };
    for (std::size_t r = 0; r + 1 < image.runs.size(); r += 2) {
        piece(image.runs[r], false);
        piece(image.runs[r + 1], true);
    }
}

}  // namespace tessera::composite::detail
