// What direct send and binary swap share: the per-pixel operation behind
// CompositeOp and the checks on a participant's image.
#pragma once

#include <span>
#include <stdexcept>
#include <string>

#include "composite_inputs.hpp"
#include "tessera/composite/alpha_composite.hpp"
#include "tessera/composite/depth_composite.hpp"
#include "tessera/composite/row_parallel.hpp"
#include "tessera/composite/schedule.hpp"

namespace tessera::composite::detail {

enum Tag : int { tag_part = 1, tag_band = 2, tag_fold = 3, tag_round = 16 };

inline void check_local(const Image& local, CompositeOp op, const char* where) {
    validate(local, where);
    if (op == CompositeOp::tile) {
        throw std::invalid_argument(std::string(where) +
                                    ": tile assembly is not a sort-last composite");
    }
    if (op == CompositeOp::depth && !local.has_depth() && !local.viewport.empty()) {
        throw std::invalid_argument(std::string(where) +
                                    ": depth composite of an image without depth");
    }
    if (op == CompositeOp::alpha && !local.has_color()) {
        throw std::invalid_argument(std::string(where) +
                                    ": alpha composite of an image without color");
    }
}

// An image for the composite of `region`, in `format`.
inline Image make_destination(const Image& like, const PixelViewport& region, ColorFormat format,
                              CompositeOp op) {
    return make_image(region, format, op == CompositeOp::depth && like.has_depth(), like.clear);
}

// Makes `result` an image of `like`'s layout over `viewport` without
// filling it: the composites and bands the schedules write tile the
// viewport, so every pixel is written. Buffers that are large enough are
// kept, which spares the page faults of a fresh allocation per frame.
inline void reset_result(Image& result, const Image& like, const PixelViewport& viewport,
                         CompositeOp op) {
    const auto pixels = static_cast<std::size_t>(viewport.area());
    result.viewport = viewport;
    result.color_format = like.color_format;
    result.premultiplied = true;
    result.clear = like.clear;
    result.roi = {};
    result.color.resize(pixels * bytes_per_pixel(like.color_format));
    result.depth.resize(op == CompositeOp::depth && like.has_depth() ? pixels : 0);
}

// Waits for the loans of `image` to be returned, however the schedule is
// left: the caller may change or free it once the schedule returns.
class ReturnOfLoans {
public:
    ReturnOfLoans(Communicator& communicator, const Image& image)
        : communicator_(communicator), image_(image) {}
    ~ReturnOfLoans() { communicator_.wait_returned(image_); }
    ReturnOfLoans(const ReturnOfLoans&) = delete;
    ReturnOfLoans& operator=(const ReturnOfLoans&) = delete;

private:
    Communicator& communicator_;
    const Image& image_;
};

// A band from a peer must be the one expected, or the result would keep
// stale pixels.
inline void check_band(const Image& band, const PixelViewport& expected, int peer,
                       const char* where) {
    if (!(band.viewport == expected)) {
        throw std::invalid_argument(std::string(where) + ": rank " + std::to_string(peer) +
                                    " sent band " + describe(band.viewport) + ", expected " +
                                    describe(expected));
    }
}

inline void composite_into(CompositeOp op, std::span<const CompositeInput> inputs,
                           Image& destination, const PixelViewport& region, int threads) {
    if (op == CompositeOp::depth) {
        composite_depth(inputs, destination, region, threads);
    } else {
        composite_alpha(inputs, destination, region, Accumulation::float32, threads);
    }
}

// Band i of n over the rows of `viewport`, edges as the planner splits.
inline PixelViewport band(const PixelViewport& viewport, int i, int n) {
    const int y0 = split_edge(i, n, viewport.h);
    const int y1 = split_edge(i + 1, n, viewport.h);
    return {viewport.x, viewport.y + y0, viewport.w, y1 - y0};
}

}  // namespace tessera::composite::detail
