#include "view_letterbox.hpp"

#include <cstdint>
#include <stdexcept>
#include <string>

namespace tessera::cli {

Viewport letterbox(int image_width, int image_height, int window_width, int window_height) {
    if (image_width <= 0 || image_height <= 0) {
        throw std::invalid_argument("letterbox: image of " + std::to_string(image_width) + "x" +
                                    std::to_string(image_height) +
                                    ", expected a positive width and height");
    }
    if (window_width <= 0 || window_height <= 0) return {};
    // Integers throughout, so that an image the window's exact size or
    // aspect fills it to the pixel, rounded to nearest otherwise.
    const std::int64_t iw = image_width, ih = image_height;
    const std::int64_t ww = window_width, wh = window_height;
    Viewport out;
    if (ww * ih <= wh * iw) {
        out.width = window_width;
        out.height = static_cast<int>((2 * ww * ih + iw) / (2 * iw));
    } else {
        out.height = window_height;
        out.width = static_cast<int>((2 * wh * iw + ih) / (2 * ih));
    }
    out.x = (window_width - out.width) / 2;
    out.y = (window_height - out.height) / 2;
    return out;
}

}  // namespace tessera::cli
