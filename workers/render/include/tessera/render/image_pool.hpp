// Image buffers kept from one frame for the next: an image shared out of the
// pool comes back to it once its last reference goes (the frame's exchange,
// a payload still on its way out), and a later take() hands its buffers out
// again. Buffers that already have the size a frame needs are neither
// allocated nor zeroed again, which at 1280x1024 is a pass over 10 MB
// saved per image and frame. Buffers an image borrows (ImageBuffer) are let
// go when it comes back, so a lender's memory is never held here.
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "tessera/composite/image.hpp"

namespace tessera::render {

class ImagePool {
public:
    // Keeps at most `capacity` images; more given back are freed.
    explicit ImagePool(std::size_t capacity = 16);

    // An image whose buffers have been used before, preferably of
    // `color_bytes` and `depth_values`, or an empty one. Its pixels and
    // fields are whatever they were: the caller sets them all.
    composite::Image take(std::size_t color_bytes, std::size_t depth_values);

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
