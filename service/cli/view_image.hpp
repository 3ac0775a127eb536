// A frame's image file (JPEG through libjpeg-turbo, PNG through
// OpenImageIO, as the server encodes them) decoded to pixels to draw.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "view_message.hpp"

namespace tessera::cli {

// RGBA8 with premultiplied alpha, as the frames were before they were
// encoded (PNG stores straight colors), rows top first as the file has them.
struct RgbaImage {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba;
};

// Throws std::runtime_error with the format and the library's message for
// bytes that are no image of that format.
RgbaImage decode_image(ImageFormat format, std::string_view bytes);

}  // namespace tessera::cli
