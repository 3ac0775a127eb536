// IEEE 754 binary16 conversions for RGBA16F images. Written without
// branches on the value so the compiler vectorizes loops that call them;
// x86-64's baseline has no F16C, and the results must not depend on the
// machine.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>

namespace tessera::composite {

// Exact: every binary16 value, NaN payloads aside, is a float.
inline float half_to_float(std::uint16_t h) {
    constexpr std::uint32_t exponent_mask = 0x7c00u << 13;
    const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000u) << 16;
    std::uint32_t bits = static_cast<std::uint32_t>(h & 0x7fffu) << 13;
    const std::uint32_t exponent = bits & exponent_mask;
    bits += (127u - 15u) << 23;
    // Infinity and NaN keep an all-ones exponent.
    const std::uint32_t special = 0u - static_cast<std::uint32_t>(exponent == exponent_mask);
    bits += special & ((128u - 16u) << 23);
    // Subnormals: renormalize through one float subtraction.
    const std::uint32_t subnormal = std::bit_cast<std::uint32_t>(
        std::bit_cast<float>(bits + (1u << 23)) - std::bit_cast<float>(113u << 23));
    const std::uint32_t is_subnormal = 0u - static_cast<std::uint32_t>(exponent == 0);
    const std::uint32_t magnitude = (subnormal & is_subnormal) | (bits & ~is_subnormal);
    return std::bit_cast<float>(magnitude | sign);
}

// Round to nearest, ties to even; overflow gives infinity, NaN stays NaN.
inline std::uint16_t float_to_half(float value) {
    const std::uint32_t input = std::bit_cast<std::uint32_t>(value);
    const std::uint32_t sign = (input & 0x80000000u) >> 16;
    const std::uint32_t magnitude = input & 0x7fffffffu;
    // Values that round to a binary16 subnormal or zero: adding 0.5 aligns
    // the float's mantissa so that the hardware's own rounding is the
    // binary16 rounding.
    constexpr std::uint32_t denormal_magic = ((127u - 15u) + (23u - 10u) + 1u) << 23;
    const float aligned = std::bit_cast<float>(magnitude) + std::bit_cast<float>(denormal_magic);
    const std::uint32_t subnormal = std::bit_cast<std::uint32_t>(aligned) - denormal_magic;
    const std::uint32_t odd = (magnitude >> 13) & 1u;
    const std::uint32_t normal = (magnitude + ((15u - 127u) << 23) + 0xfffu + odd) >> 13;
    // Infinity 0x7c00, NaN 0x7e00.
    const std::uint32_t special =
        0x7c00u | (static_cast<std::uint32_t>(magnitude > 0x7f800000u) << 9);
    const std::uint32_t is_special = 0u - static_cast<std::uint32_t>(magnitude >= 0x47800000u);
    const std::uint32_t is_subnormal = 0u - static_cast<std::uint32_t>(magnitude < 0x38800000u);
    const std::uint32_t finite = (subnormal & is_subnormal) | (normal & ~is_subnormal);
    const std::uint32_t out = (special & is_special) | (finite & ~is_special);
    return static_cast<std::uint16_t>(out | sign);
}

// `count` values, bit for bit as the functions above on every machine
// (NaN payloads included); the halves are stored in native byte order at
// any alignment. Where the CPU has F16C they convert eight values per
// instruction.
void half_to_float_row(const std::uint8_t* halves, float* floats, std::size_t count);
void float_to_half_row(const float* floats, std::uint8_t* halves, std::size_t count);

}  // namespace tessera::composite
