// Final images as files for viewers: PNG (lossless, through libspng) and
// JPEG (through libjpeg-turbo, the hot path of streaming).
#pragma once

#include <cstdint>
#include <vector>

#include "tessera/composite/image.hpp"

namespace tessera::server {

// RGBA8 color, rows bottom-up as images travel, written top row first as
// files expect. Throws std::invalid_argument for an image without RGBA8
// color, std::runtime_error with the library's message.
std::vector<std::uint8_t> encode_png(const composite::Image& image);
std::vector<std::uint8_t> encode_jpeg(const composite::Image& image, int quality);

// Half the width and height (rounded up), each pixel the mean of the 2x2
// it covers: what a viewer shows while the camera moves, at a quarter of
// the bytes to encode and send.
composite::Image halved(const composite::Image& image);

}  // namespace tessera::server
