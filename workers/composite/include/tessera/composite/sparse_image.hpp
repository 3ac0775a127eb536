// An image that keeps only its active pixels, as IceT's sparse images do:
// inside the region of interest, runs of inactive and active pixels, and
// the active pixels' color and depth packed in order. A pixel is active
// when its color or depth differs bit for bit from the clear value, the
// test the region of interest is made of, so the bounding box is the first
// cut and the runs the second: empty background costs a run, not pixels.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "tessera/composite/image.hpp"

namespace tessera::composite {

struct SparseImage {
    // As Image: offset and size in the destination channel, rows bottom-up.
    PixelViewport viewport;
    ColorFormat color_format = ColorFormat::none;
    bool premultiplied = true;
    bool depth = false;
    ClearValue clear;
    // Relative to the viewport. The runs cover it, rows bottom-up; every
    // pixel outside it is inactive.
    PixelViewport roi;
    // Pairs (inactive, active) of pixel counts over the region of
    // interest's pixels, row after row; a run may cross rows. Their sum is
    // the region's area.
    std::vector<std::uint32_t> runs;
    // The active pixels alone, in run order: bytes_per_pixel(color_format)
    // bytes and one float each. Either may borrow memory, as Image's do.
    ImageBuffer<std::uint8_t> color;
    ImageBuffer<float> depth_values;

    std::size_t active_pixels() const;
    bool has_color() const { return color_format != ColorFormat::none; }
};

// The active pixels of `image`.
SparseImage to_sparse(const Image& image);

// When a sparse image is worth making instead of sending or compositing
// the region of interest's rows.
struct SparseWorth {
    // Its active pixels and runs take at most this share of the bytes of
    // all the region's pixels.
    double max_share = 0.9;
    // Its active runs are at least this long on average: each run costs a
    // step to scan, pack and composite, so fine-grained coverage (pixels
    // scattered over the region) costs more that way than all of its rows.
    double min_run = 1;
};

// The same, or nothing when it is not worth it. Every eighth row is
// sampled first, so a mostly active image is turned down without a full
// pass.
std::optional<SparseImage> to_sparse(const Image& image, const SparseWorth& worth);

// The dense image: inactive pixels at the clear value. `image`'s buffers
// are kept when they have the right size, as a reused image's are.
void to_dense(const SparseImage& sparse, Image& image);
Image to_dense(const SparseImage& sparse);

// Throws std::invalid_argument naming `where` when the runs do not cover
// the region of interest, the region leaves the viewport, or the buffers
// do not hold exactly the active pixels: sparse images arrive from the
// network and are checked before any kernel reads them.
void validate(const SparseImage& image, const char* where);

// An input of a sparse composite and its place in the composite order.
struct SparseInput {
    const SparseImage* image = nullptr;
    int order = 0;
};

}  // namespace tessera::composite
