// F16C rounds to nearest even and handles subnormals as the scalar
// conversions do, so finite values and infinities convert alike; it
// differs on NaN (it quiets signalling NaNs and keeps float payloads), so
// a block of eight holding a NaN or infinity takes the scalar path. Images
// hold such values rarely, if ever.
#include "tessera/composite/half.hpp"

#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace tessera::composite {

namespace {

void half_to_float_scalar(const std::uint8_t* halves, float* floats, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
        std::uint16_t h;
        std::memcpy(&h, halves + 2 * i, 2);
        floats[i] = half_to_float(h);
    }
}

void float_to_half_scalar(const float* floats, std::uint8_t* halves, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
        const std::uint16_t h = float_to_half(floats[i]);
        std::memcpy(halves + 2 * i, &h, 2);
    }
}

#if defined(__x86_64__)

__attribute__((target("f16c"))) void half_to_float_f16c(const std::uint8_t* halves, float* floats,
                                                        std::size_t count) {
    const __m128i exponent = _mm_set1_epi16(0x7c00);
    std::size_t i = 0;
    for (; i + 8 <= count; i += 8) {
        const __m128i h = _mm_loadu_si128(reinterpret_cast<const __m128i*>(halves + 2 * i));
        const __m128i special = _mm_cmpeq_epi16(_mm_and_si128(h, exponent), exponent);
        if (_mm_movemask_epi8(special) != 0) {
            half_to_float_scalar(halves + 2 * i, floats + i, 8);
            continue;
        }
        _mm256_storeu_ps(floats + i, _mm256_cvtph_ps(h));
    }
    half_to_float_scalar(halves + 2 * i, floats + i, count - i);
}

__attribute__((target("f16c"))) void float_to_half_f16c(const float* floats, std::uint8_t* halves,
                                                        std::size_t count) {
    std::size_t i = 0;
    for (; i + 8 <= count; i += 8) {
        const __m256 f = _mm256_loadu_ps(floats + i);
        if (_mm256_movemask_ps(_mm256_cmp_ps(f, f, _CMP_UNORD_Q)) != 0) {
            float_to_half_scalar(floats + i, halves + 2 * i, 8);
            continue;
        }
        _mm_storeu_si128(reinterpret_cast<__m128i*>(halves + 2 * i),
                         _mm256_cvtps_ph(f, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
    }
    float_to_half_scalar(floats + i, halves + 2 * i, count - i);
}

bool has_f16c() { return __builtin_cpu_supports("f16c") != 0; }

#endif

}  // namespace

void half_to_float_row(const std::uint8_t* halves, float* floats, std::size_t count) {
#if defined(__x86_64__)
    if (has_f16c()) return half_to_float_f16c(halves, floats, count);
#endif
    half_to_float_scalar(halves, floats, count);
}

void float_to_half_row(const float* floats, std::uint8_t* halves, std::size_t count) {
#if defined(__x86_64__)
    if (has_f16c()) return float_to_half_f16c(floats, halves, count);
#endif
    float_to_half_scalar(floats, halves, count);
}

}  // namespace tessera::composite
