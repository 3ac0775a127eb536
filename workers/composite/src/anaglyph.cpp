#include "tessera/composite/anaglyph.hpp"

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include "tessera/composite/roi.hpp"

namespace tessera::composite {

namespace {

static_assert(std::endian::native == std::endian::little,
              "anaglyph reads an rgba8 pixel as one word, red in its lowest byte");

// A pixel's four bytes as one word, red in the lowest byte.
std::uint32_t channel_bits(bool on, int channel) {
    return on ? std::uint32_t{0xFF} << (8 * channel) : 0;
}

}  // namespace

void anaglyph(const Image& left, Image& right, const core::Anaglyph& masks) {
    validate(left, "anaglyph left eye");
    validate(right, "anaglyph right eye");
    if (left.color_format != ColorFormat::rgba8 || right.color_format != ColorFormat::rgba8) {
        throw std::invalid_argument("anaglyph: eyes in " +
                                    std::string(to_string(left.color_format)) + " and " +
                                    to_string(right.color_format) + ", expected rgba8 for both");
    }
    if (left.viewport != right.viewport || !(left.clear == right.clear)) {
        throw std::invalid_argument("anaglyph: the eyes differ in viewport or clear value");
    }
    const std::uint32_t from_right = channel_bits(masks.right.red, 0) |
                                     channel_bits(masks.right.green, 1) |
                                     channel_bits(masks.right.blue, 2) | 0xFF000000u;
    const std::uint32_t from_left =
        ~from_right & (channel_bits(masks.left.red, 0) | channel_bits(masks.left.green, 1) |
                       channel_bits(masks.left.blue, 2));
    const std::uint32_t from_clear = ~(from_right | from_left);
    std::uint32_t clear = 0;
    std::memcpy(&clear, clear_color_bytes(ColorFormat::rgba8, right.clear).data(), sizeof clear);
    const std::uint8_t* l = left.color.data();
    std::uint8_t* r = right.color.data();
    const std::size_t pixels = static_cast<std::size_t>(right.viewport.area());
    for (std::size_t i = 0; i < pixels; ++i) {
        std::uint32_t a = 0;
        std::uint32_t b = 0;
        std::memcpy(&a, l + 4 * i, 4);
        std::memcpy(&b, r + 4 * i, 4);
        const std::uint32_t out = (b & from_right) | (a & from_left) | (clear & from_clear);
        std::memcpy(r + 4 * i, &out, 4);
    }
    update_roi(right);
}

}  // namespace tessera::composite
