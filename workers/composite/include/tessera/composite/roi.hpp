// Region of interest: the bounding box of the pixels that differ from the
// image's clear value, so transfers and compositing skip empty space.
#pragma once

#include "tessera/composite/image.hpp"

namespace tessera::composite {

// Bounding box, relative to the image, of every pixel whose color or depth
// differs bit for bit from image.clear; empty ({0, 0, 0, 0}) when none does.
PixelViewport detect_roi(const Image& image, int threads = 1);

// The same box where only the pixels inside `within` (relative to the
// image, and inside it) may differ from the clear value: the rest is not
// read. std::invalid_argument when `within` leaves the image.
PixelViewport detect_roi(const Image& image, const PixelViewport& within, int threads = 1);

// Sets image.roi to detect_roi(image, threads).
void update_roi(Image& image, int threads = 1);
// Sets image.roi to detect_roi(image, within, threads).
void update_roi(Image& image, const PixelViewport& within, int threads = 1);

// Writes the clear value into every pixel outside image.roi, which makes
// it true that they hold it.
void clear_outside_roi(Image& image);
// The same for the pixels inside `within` alone: where the image's
// pixels outside `within` already hold the clear value (an image whose
// buffers held another with region of interest `within`).
void clear_outside_roi(Image& image, const PixelViewport& within);

// The smallest rectangle holding both; an empty rectangle adds nothing.
PixelViewport unite(const PixelViewport& a, const PixelViewport& b);

// The common part, or {0, 0, 0, 0} when they do not overlap.
PixelViewport intersect(const PixelViewport& a, const PixelViewport& b);

}  // namespace tessera::composite
