// Image buffers kept from one frame for the next: an image shared out of the
// pool comes back to it once its last reference goes (the frame's exchange,
// a payload still on its way out), and a later take() hands its buffers out
// again. Buffers that already have the size a frame needs are neither
// allocated nor zeroed again, which at 1280x1024 is a pass over 10 MB
// saved per image and frame. Buffers an image borrows (ImageBuffer) are let
// go when it comes back, so a lender's memory is never held here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "tessera/composite/image.hpp"

namespace tessera::render {

// What a readback or capture reads into: where the image lies in the
// destination channel, and the buffers it has.
struct ImageShape {
    core::PixelViewport viewport;
    composite::ColorFormat color_format = composite::ColorFormat::none;
    bool depth = false;
    composite::ClearValue clear;

    std::size_t pixels() const { return std::size_t(viewport.w) * std::size_t(viewport.h); }
    std::size_t color_bytes() const { return pixels() * composite::bytes_per_pixel(color_format); }
    std::size_t depth_values() const { return depth ? pixels() : 0; }
    // An image of this shape whose buffers are `color` and `depth`, which
    // must have its sizes (std::invalid_argument naming `where` if not).
    // Its region of interest is the whole image: what the buffers hold is
    // not known.
    composite::Image image(composite::ImageBuffer<std::uint8_t> color,
                           composite::ImageBuffer<float> depth, const char* where) const;
    // Whether `image` has this shape, buffers included.
    bool fits(const composite::Image& image) const;
};

class ImagePool {
public:
    // Keeps at most `capacity` images; more given back are freed.
    explicit ImagePool(std::size_t capacity = 16);

    // An image whose buffers of `color_bytes` and `depth_values` have been
    // used before, or an empty one where the pool has none of that size.
    // Its pixels and fields are whatever they were: the caller sets them.
    // Of such images, one that lay at `where` when there is one: frame
    // after frame it held the same part of much the same picture, so the
    // pixels a reader must clear (those of its old region of interest
    // outside the new one) are fewest.
    composite::Image take(std::size_t color_bytes, std::size_t depth_values,
                          const core::PixelViewport& where = {});
    // An image of `shape`, buffers sized to it, for a readback or capture
    // to write every pixel into. Buffers of that size when the pool has
    // them, else new ones. Its region of interest says where its pixels
    // may differ from the shape's clear value: the last image's, where
    // its buffers held one of the same size, format and clear value (by
    // Image's contract it holds that value everywhere else), else all of
    // it. A read then writes the clear value only inside that region.
    composite::Image take(const ImageShape& shape);

    // `image` for readers on any thread; it returns to this pool when the
    // last reference goes, also after the pool itself is gone (then it is
    // freed).
    std::shared_ptr<const composite::Image> share(composite::Image image);

    // Gives buffers back at once.
    void give(composite::Image image);

    std::size_t size() const;

private:
    struct Spare {
        std::mutex mutex;
        std::size_t capacity = 0;
        std::vector<composite::Image> images;
        void give(composite::Image image);
    };
    std::shared_ptr<Spare> spare_;
};

}  // namespace tessera::render
