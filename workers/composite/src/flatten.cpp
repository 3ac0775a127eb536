// What "over" adds to a channel depends on the pixel's alpha and the
// channel alone, and is at most 255: a table of 256 words holds each
// channel's addend in its byte and 255 in alpha's, and one saturating byte
// add then gives min(255, c + added) for the four channels at once, alpha
// 255 with them. The table holds the exact rounding of the double formula,
// so the vector and the scalar loop give the same bytes. Per pixel in
// floating point this cost more than the whole composite of a translucent
// frame.
#include "tessera/composite/flatten.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/composite/roi.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace tessera::composite {
namespace {

using Addends = std::array<std::uint32_t, 256>;

Addends addends(const std::array<double, 3>& background) {
    Addends table{};
    for (std::uint32_t a = 0; a < 256; ++a) {
        const double keep = 1 - a / 255.0;
        std::uint32_t word = 0xFF000000u;
        for (std::uint32_t c = 0; c < 3; ++c) {
            const auto added =
                static_cast<std::uint32_t>(std::floor(keep * background[c] * 255 + .5));
            word |= added << (8 * c);
        }
        table[a] = word;
    }
    return table;
}

// Per byte, min(255, x + y).
std::uint32_t saturating_add(std::uint32_t x, std::uint32_t y) {
    std::uint32_t out = 0;
    for (int shift = 0; shift < 32; shift += 8) {
        const std::uint32_t sum = ((x >> shift) & 0xFFu) + ((y >> shift) & 0xFFu);
        out |= (sum > 0xFFu ? 0xFFu : sum) << shift;
    }
    return out;
}

// `n` pixels of packed little-endian RGBA8 at `p`, in place.
void over(std::uint8_t* p, std::size_t n, const Addends& table) {
    std::size_t i = 0;
#if defined(__SSE2__)
    for (; i + 4 <= n; i += 4) {
        std::uint32_t w[4];
        std::memcpy(w, p + 4 * i, sizeof w);
        const __m128i pixels = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 4 * i));
        const __m128i added =
            _mm_set_epi32(static_cast<int>(table[w[3] >> 24]), static_cast<int>(table[w[2] >> 24]),
                          static_cast<int>(table[w[1] >> 24]), static_cast<int>(table[w[0] >> 24]));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(p + 4 * i), _mm_adds_epu8(pixels, added));
    }
#endif
    for (; i < n; ++i) {
        std::uint32_t w;
        std::memcpy(&w, p + 4 * i, 4);
        w = saturating_add(w, table[w >> 24]);
        std::memcpy(p + 4 * i, &w, 4);
    }
}

}  // namespace

void flatten(Image& image, const std::array<double, 3>& background) {
    validate(image, "flatten");
    if (image.color_format != ColorFormat::rgba8) {
        throw std::invalid_argument(std::string("flatten: ") + to_string(image.color_format) +
                                    " color, expected rgba8");
    }
    if (!image.premultiplied) {
        throw std::invalid_argument("flatten: straight alpha, expected premultiplied color");
    }
    for (const double b : background) {
        if (!(b >= 0 && b <= 1)) {
            throw std::invalid_argument("flatten: background channel " + std::to_string(b) +
                                        ", expected one in [0, 1]");
        }
    }
    static_assert(std::endian::native == std::endian::little, "pixels are read as RGBA words");
    const Addends table = addends(background);
    // Outside the region of interest every pixel is the clear color: it is
    // flattened once and copied, so a sparse frame pays per pixel only for
    // its region.
    const auto row_bytes = static_cast<std::size_t>(image.viewport.w) * 4;
    const auto clear = clear_color_bytes(ColorFormat::rgba8, image.clear);
    std::vector<std::uint8_t> clear_row(row_bytes);
    for (std::size_t x = 0; x < row_bytes; x += 4) std::memcpy(&clear_row[x], clear.data(), 4);
    over(clear_row.data(), static_cast<std::size_t>(image.viewport.w), table);
    const PixelViewport& roi = image.roi;
    std::uint8_t* color = image.color.data();
    for (int y = 0; y < image.viewport.h; ++y) {
        std::uint8_t* row = color + static_cast<std::size_t>(y) * row_bytes;
        const bool inside = !roi.empty() && y >= roi.y && y < roi.y + roi.h;
        const std::size_t left = inside ? static_cast<std::size_t>(roi.x) * 4 : row_bytes;
        const std::size_t right = inside ? static_cast<std::size_t>(roi.x + roi.w) * 4 : row_bytes;
        std::memcpy(row, clear_row.data(), left);
        over(row + left, (right - left) / 4, table);
        std::memcpy(row + right, clear_row.data() + right, row_bytes - right);
    }
    image.clear.color = {static_cast<float>(background[0]), static_cast<float>(background[1]),
                         static_cast<float>(background[2]), 1.f};
    // Outside the old region of interest every pixel is now the new clear
    // color: only inside it can one differ.
    const PixelViewport old_roi = roi;
    update_roi(image, old_roi);
}

}  // namespace tessera::composite
