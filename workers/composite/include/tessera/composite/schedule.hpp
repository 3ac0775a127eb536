// Sort-last compositing schedules and the one place that picks among them,
// as IceT's select.c does: every participant holds a full-viewport image
// of its part of the data, rank r's image has composite order r, and the
// composite lands on rank 0.
#pragma once

#include <span>

#include "tessera/composite/communicator.hpp"
#include "tessera/composite/image.hpp"
#include "tessera/core/frame_plan.hpp"

namespace tessera::composite {

using core::CompositeOp;

enum class Schedule : std::uint8_t { direct_send, binary_swap };

const char* to_string(Schedule schedule);

// The composite a schedule computes, in one process: depth as
// composite_depth, alpha as composite_alpha with float accumulation into
// the images' color format. images[i] has order i; all share one
// viewport, color format and clear value.
Image composite_images(std::span<const Image> images, CompositeOp op, int threads = 1);

// Called by every participant with its own image, whose region of
// interest is current (update_roi after readback). On rank 0 `result`
// becomes the composite, reusing its buffers when they are large enough
// (a destination channel keeps one across frames); other ranks leave it
// untouched. Depth results equal composite_images bit for bit; alpha
// results of rgba8 images are within one unit of the last place (binary
// swap re-associates "over").
void composite_sort_last(Schedule schedule, Communicator& communicator, const Image& local,
                         CompositeOp op, Image& result, int threads = 1);

}  // namespace tessera::composite
