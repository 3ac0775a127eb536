#include "tessera/core/tiling.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "number_text.hpp"

namespace tessera::core {

namespace {

// 1 / fraction_edge_grid, as an integer so that the rounding to pixels below
// is exact.
constexpr std::int64_t grid_steps = 100'000'000;

using detail::number_text;

std::string number_text(const PixelViewport& v) {
    return "[" + std::to_string(v.x) + " " + std::to_string(v.y) + " " + std::to_string(v.w) + " " +
           std::to_string(v.h) + "]";
}

std::int64_t snapped(double edge) { return std::llround(edge * static_cast<double>(grid_steps)); }

// Pixels from the parent's origin to a snapped edge, rounded half up:
// floor(steps * size / grid_steps + 1/2) in integers. steps ≤ grid_steps and
// size < 2^31 keep the product below 2^58.
int pixel_edge(std::int64_t steps, int size) {
    return static_cast<int>((steps * size + grid_steps / 2) / grid_steps);
}

}  // namespace

PixelViewport apply_viewport(const PixelViewport& parent, const Viewport& fraction) {
    const bool finite = std::isfinite(fraction.x) && std::isfinite(fraction.y) &&
                        std::isfinite(fraction.w) && std::isfinite(fraction.h);
    if (!finite || fraction.w < 0 || fraction.h < 0) {
        throw std::invalid_argument("apply_viewport: viewport " + number_text(fraction) +
                                    "; expected finite values with w, h >= 0");
    }
    if (parent.w < 0 || parent.h < 0) {
        throw std::invalid_argument("apply_viewport: parent pixel viewport " + number_text(parent) +
                                    "; expected w, h >= 0");
    }
    const std::int64_t x0 = snapped(fraction.x);
    const std::int64_t x1 = snapped(fraction.x + fraction.w);
    const std::int64_t y0 = snapped(fraction.y);
    const std::int64_t y1 = snapped(fraction.y + fraction.h);
    if (x0 < 0 || y0 < 0 || x1 > grid_steps || y1 > grid_steps) {
        throw std::invalid_argument("apply_viewport: viewport " + number_text(fraction) +
                                    " reaches outside its parent; expected edges in [0 1]");
    }
    const int left = pixel_edge(x0, parent.w);
    const int bottom = pixel_edge(y0, parent.h);
    return {parent.x + left, parent.y + bottom, pixel_edge(x1, parent.w) - left,
            pixel_edge(y1, parent.h) - bottom};
}

Viewport relative_viewport(const PixelViewport& outer, const PixelViewport& inner) {
    if (outer.empty()) {
        throw std::invalid_argument("relative_viewport: outer pixel viewport " +
                                    number_text(outer) + " is empty; expected w, h > 0");
    }
    const double w = outer.w;
    const double h = outer.h;
    return {(inner.x - outer.x) / w, (inner.y - outer.y) / h, inner.w / w, inner.h / h};
}

Viewport relative_viewport(const Viewport& outer, const Viewport& inner) {
    if (!(outer.w > 0) || !(outer.h > 0) || !std::isfinite(outer.w) || !std::isfinite(outer.h)) {
        throw std::invalid_argument("relative_viewport: outer viewport " + number_text(outer) +
                                    "; expected finite w, h > 0");
    }
    return {(inner.x - outer.x) / outer.w, (inner.y - outer.y) / outer.h, inner.w / outer.w,
            inner.h / outer.h};
}

std::optional<Viewport> intersect(const Viewport& a, const Viewport& b) {
    const double x0 = std::max(a.x, b.x);
    const double y0 = std::max(a.y, b.y);
    const double x1 = std::min(a.x + a.w, b.x + b.w);
    const double y1 = std::min(a.y + a.h, b.y + b.h);
    if (!(x1 - x0 > fraction_edge_grid) || !(y1 - y0 > fraction_edge_grid)) return std::nullopt;
    return Viewport{x0, y0, x1 - x0, y1 - y0};
}

Viewport compose(const Viewport& parent, const Viewport& child) {
    return {parent.x + parent.w * child.x, parent.y + parent.h * child.y, parent.w * child.w,
            parent.h * child.h};
}

}  // namespace tessera::core
