// Vectorization: the 8-bit "over" (over8, over8_in_place) is written in
// SSE2, the x86-64 baseline, four pixels at a time on 16-bit lanes, as the
// compiler's own vectorization of the per-pixel loop spent most of its time
// moving each pixel's alpha across lanes; elsewhere, and for the last
// pixels of a row, the scalar loop gives the same bits. The float "over"
// is written in AVX2 (over_row_avx, two pixels at a time, rgba8 and rgba16f
// converted in the same loop) where the CPU has it and F16C, since the compiler's
// vectorization of over_row at the baseline moved each alpha across lanes
// too; load_row and store_row vectorize for rgba8 and rgba32f (GCC 12, -O3;
// check with -fopt-info-vec-optimized). Rows that are rgba16f in and out,
// the float path of volume sessions, blend in registers (over_half_avx):
// every input read once, the sum rounded to half once, no float row in
// between.
#include "tessera/composite/alpha_composite.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "composite_inputs.hpp"
#include "tessera/composite/half.hpp"
#include "tessera/composite/row_parallel.hpp"

namespace tessera::composite {

namespace {

// Value c of the half pixel at p.
inline std::uint16_t load_half(const std::uint8_t* p, int c) {
    std::uint16_t h;
    std::memcpy(&h, p + 2 * c, 2);
    return h;
}

// round(x / 255) for x in [0, 255 * 255]: with t = x + 128,
// (t + (t >> 8)) >> 8 equals (x + 127) / 255, which is exact rounding to
// nearest because x / 255 is never a half-integer (255 is odd). The sum
// stays below 2^16, so the arithmetic fits 16-bit lanes.
inline std::uint16_t div255(std::uint16_t x) {
    const auto t = static_cast<std::uint16_t>(x + 128u);
    return static_cast<std::uint16_t>((t + (t >> 8)) >> 8);
}

// front over back, per channel: f + round(b * (255 - f_a) / 255). Valid
// premultiplied input (c <= a) never exceeds 255; the clamp keeps invalid
// input from wrapping.
inline std::uint8_t over_channel(std::uint8_t front, std::uint8_t back, std::uint16_t inverse) {
    const auto sum =
        static_cast<std::uint16_t>(front + div255(static_cast<std::uint16_t>(back * inverse)));
    return static_cast<std::uint8_t>(sum > 255 ? 255 : sum);
}

// Pixels [from, n) of front over back, one at a time.
void over8_scalar(const std::uint8_t* front, const std::uint8_t* back, std::uint8_t* out, int from,
                  int n) {
    for (int i = from; i < n; ++i) {
        const auto inverse = static_cast<std::uint16_t>(255 - front[4 * i + 3]);
        for (int c = 0; c < 4; ++c) {
            out[4 * i + c] = over_channel(front[4 * i + c], back[4 * i + c], inverse);
        }
    }
}

#if defined(__SSE2__)
// over_channel on two pixels widened to 16-bit lanes: each pixel's inverse
// alpha copied into its four lanes, then f + div255(b * inverse) exactly
// as the scalar code computes it (every intermediate below 2^16). The
// saturating pack that follows is the scalar clamp to 255.
inline __m128i over_wide(__m128i front, __m128i back) {
    const __m128i alpha = _mm_shufflehi_epi16(_mm_shufflelo_epi16(front, _MM_SHUFFLE(3, 3, 3, 3)),
                                              _MM_SHUFFLE(3, 3, 3, 3));
    const __m128i inverse = _mm_sub_epi16(_mm_set1_epi16(255), alpha);
    const __m128i t = _mm_add_epi16(_mm_mullo_epi16(back, inverse), _mm_set1_epi16(128));
    return _mm_add_epi16(front, _mm_srli_epi16(_mm_add_epi16(t, _mm_srli_epi16(t, 8)), 8));
}

// Four pixels of front over back; `out` may be `back`.
inline void over8_four(const std::uint8_t* front, const std::uint8_t* back, std::uint8_t* out) {
    const __m128i zero = _mm_setzero_si128();
    const __m128i f = _mm_loadu_si128(reinterpret_cast<const __m128i*>(front));
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(back));
    const __m128i low = over_wide(_mm_unpacklo_epi8(f, zero), _mm_unpacklo_epi8(b, zero));
    const __m128i high = over_wide(_mm_unpackhi_epi8(f, zero), _mm_unpackhi_epi8(b, zero));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(low, high));
}
#endif

#if defined(__x86_64__)
// over_wide on four pixels, where the CPU has AVX2.
__attribute__((target("avx2"))) inline __m256i over_wide8(__m256i front, __m256i back) {
    const __m256i alpha = _mm256_shufflehi_epi16(
        _mm256_shufflelo_epi16(front, _MM_SHUFFLE(3, 3, 3, 3)), _MM_SHUFFLE(3, 3, 3, 3));
    const __m256i inverse = _mm256_sub_epi16(_mm256_set1_epi16(255), alpha);
    const __m256i t = _mm256_add_epi16(_mm256_mullo_epi16(back, inverse), _mm256_set1_epi16(128));
    return _mm256_add_epi16(front,
                            _mm256_srli_epi16(_mm256_add_epi16(t, _mm256_srli_epi16(t, 8)), 8));
}

// front over back eight pixels at a time, as far as whole eights go;
// returns how many pixels it did. Unpacking and packing both work within
// each 128-bit half, so the pixels come out in order.
__attribute__((target("avx2"))) int over8_avx2(const std::uint8_t* front, const std::uint8_t* back,
                                               std::uint8_t* out, int n) {
    const __m256i zero = _mm256_setzero_si256();
    int i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256i f = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(front + 4 * i));
        const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(back + 4 * i));
        const __m256i low =
            over_wide8(_mm256_unpacklo_epi8(f, zero), _mm256_unpacklo_epi8(b, zero));
        const __m256i high =
            over_wide8(_mm256_unpackhi_epi8(f, zero), _mm256_unpackhi_epi8(b, zero));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + 4 * i),
                            _mm256_packus_epi16(low, high));
    }
    return i;
}

const bool has_avx2 = __builtin_cpu_supports("avx2");

const bool has_avx2_f16c = has_avx2 && __builtin_cpu_supports("f16c");

// over_row on float accumulation two pixels at a time, from rgba8, rgba16f
// or rgba32f rows: the loads (rgba8 divided by 255, as Rgba8::load does),
// the multiply and the add over_row does, in its order and unfused, so the
// bits agree with it. A pair holding a half NaN or infinity converts as
// half_to_float does (F16C quiets signalling NaNs). Returns how many pixels
// it did.
__attribute__((target("avx2,f16c"))) int over_row_avx(const std::uint8_t* src, ColorFormat format,
                                                      float* acc, int n) {
    const __m256 one = _mm256_set1_ps(1.f);
    const __m256 full = _mm256_set1_ps(255.f);
    const __m128i exponent = _mm_set1_epi16(0x7c00);
    int i = 0;
    for (; i + 2 <= n; i += 2) {
        __m256 front;
        if (format == ColorFormat::rgba8) {
            const __m128i bytes = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(src + 4 * i));
            front = _mm256_div_ps(_mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes)), full);
        } else if (format == ColorFormat::rgba16f) {
            const __m128i h = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + 8 * i));
            if (_mm_movemask_epi8(_mm_cmpeq_epi16(_mm_and_si128(h, exponent), exponent)) != 0) {
                alignas(32) float converted[8];
                half_to_float_row(src + 8 * i, converted, 8);
                front = _mm256_load_ps(converted);
            } else {
                front = _mm256_cvtph_ps(h);
            }
        } else {
            front = _mm256_loadu_ps(reinterpret_cast<const float*>(src) + 4 * i);
        }
        const __m256 inverse =
            _mm256_sub_ps(one, _mm256_permute_ps(front, _MM_SHUFFLE(3, 3, 3, 3)));
        const __m256 back = _mm256_loadu_ps(acc + 4 * i);
        _mm256_storeu_ps(acc + 4 * i, _mm256_add_ps(front, _mm256_mul_ps(back, inverse)));
    }
    return i;
}
#endif

#if defined(__x86_64__)
// Pixels [from, to) of k rgba16f rows, rows[0] the back one, over one
// another in float and rounded to half once, converting a value at a time:
// composite_float's bits, half NaNs and infinities included.
void over_half_scalar(const std::uint8_t* const* rows, std::size_t k, std::uint8_t* out, int from,
                      int to) {
    for (int i = from; i < to; ++i) {
        const std::size_t at = 8 * static_cast<std::size_t>(i);
        float acc[4];
        for (int c = 0; c < 4; ++c) acc[c] = half_to_float(load_half(rows[0] + at, c));
        for (std::size_t r = 1; r < k; ++r) {
            const float inverse = 1.f - half_to_float(load_half(rows[r] + at, 3));
            for (int c = 0; c < 4; ++c) {
                acc[c] = half_to_float(load_half(rows[r] + at, c)) + acc[c] * inverse;
            }
        }
        for (int c = 0; c < 4; ++c) {
            const std::uint16_t h = float_to_half(acc[c]);
            std::memcpy(out + at + 2 * static_cast<std::size_t>(c), &h, 2);
        }
    }
}

// Lanes set where a half is a NaN or an infinity (exponent all ones).
__attribute__((target("avx2"))) inline __m256i special_halves(__m256i h) {
    const __m256i exponent = _mm256_set1_epi16(0x7c00);
    return _mm256_cmpeq_epi16(_mm256_and_si256(h, exponent), exponent);
}

// over_half_scalar four pixels at a time, as far as whole fours go, in
// registers: F16C converts as the scalar code does but for half NaNs and
// infinities, so a block where an input holds one is done again by the
// scalar code (finite inputs never sum to a NaN, and the stores of other
// blocks match). The "over" is composite_float's, in its order and
// unfused. `out` may be one of the rows: a block is read whole before it
// is written. Returns how many pixels it did.
__attribute__((target("avx2,f16c"))) int over_half_avx(const std::uint8_t* const* rows,
                                                       std::size_t k, std::uint8_t* out, int n) {
    const __m256 one = _mm256_set1_ps(1.f);
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        const std::size_t at = 8 * static_cast<std::size_t>(i);
        __m256i h = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rows[0] + at));
        __m256i odd = special_halves(h);
        __m256 low = _mm256_cvtph_ps(_mm256_castsi256_si128(h));
        __m256 high = _mm256_cvtph_ps(_mm256_extracti128_si256(h, 1));
        for (std::size_t r = 1; r < k; ++r) {
            h = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rows[r] + at));
            odd = _mm256_or_si256(odd, special_halves(h));
            const __m256 front_low = _mm256_cvtph_ps(_mm256_castsi256_si128(h));
            const __m256 front_high = _mm256_cvtph_ps(_mm256_extracti128_si256(h, 1));
            const __m256 inverse_low =
                _mm256_sub_ps(one, _mm256_permute_ps(front_low, _MM_SHUFFLE(3, 3, 3, 3)));
            const __m256 inverse_high =
                _mm256_sub_ps(one, _mm256_permute_ps(front_high, _MM_SHUFFLE(3, 3, 3, 3)));
            low = _mm256_add_ps(front_low, _mm256_mul_ps(low, inverse_low));
            high = _mm256_add_ps(front_high, _mm256_mul_ps(high, inverse_high));
        }
        if (_mm256_movemask_epi8(odd) != 0) {
            over_half_scalar(rows, k, out, i, i + 4);
            continue;
        }
        constexpr int rounding = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
        _mm256_storeu_si256(
            reinterpret_cast<__m256i*>(out + at),
            _mm256_set_m128i(_mm256_cvtps_ph(high, rounding), _mm256_cvtps_ph(low, rounding)));
    }
    return i;
}
#endif

// front over back into out; `out` may be `back` (over8_in_place).
void over8(const std::uint8_t* front, const std::uint8_t* back, std::uint8_t* out, int n) {
    int i = 0;
#if defined(__x86_64__)
    if (has_avx2) i = over8_avx2(front, back, out, n);
#endif
#if defined(__SSE2__)
    for (; i + 4 <= n; i += 4) over8_four(front + 4 * i, back + 4 * i, out + 4 * i);
#endif
    over8_scalar(front, back, out, i, n);
}

void over8_in_place(const std::uint8_t* front, std::uint8_t* inout, int n) {
    over8(front, inout, inout, n);
}

struct Rgba8 {
    static float load(const std::uint8_t* p, int i) { return static_cast<float>(p[i]) / 255.f; }
    static void store(std::uint8_t* p, int i, float v) {
        // maxps and minps: NaN clamps to 0 and the loop stays branch-free.
        float c = v > 0.f ? v : 0.f;
        c = c < 1.f ? c : 1.f;
        p[i] = static_cast<std::uint8_t>(static_cast<int>(c * 255.f + 0.5f));
    }
};

struct Rgba16f {
    static float load(const std::uint8_t* p, int i) {
        std::uint16_t h;
        std::memcpy(&h, p + 2 * i, 2);
        return half_to_float(h);
    }
    static void store(std::uint8_t* p, int i, float v) {
        const std::uint16_t h = float_to_half(v);
        std::memcpy(p + 2 * i, &h, 2);
    }
};

struct Rgba32f {
    static float load(const std::uint8_t* p, int i) {
        float f;
        std::memcpy(&f, p + 4 * i, 4);
        return f;
    }
    static void store(std::uint8_t* p, int i, float v) { std::memcpy(p + 4 * i, &v, 4); }
};

template <typename Format>
void load_row(const std::uint8_t* __restrict src, float* __restrict acc, int n) {
    for (int i = 0; i < 4 * n; ++i) acc[i] = Format::load(src, i);
}

template <typename Format>
void over_row(const std::uint8_t* __restrict src, float* __restrict acc, int n) {
    for (int i = 0; i < n; ++i) {
        const float inverse = 1.f - Format::load(src, 4 * i + 3);
        for (int c = 0; c < 4; ++c) {
            acc[4 * i + c] = Format::load(src, 4 * i + c) + acc[4 * i + c] * inverse;
        }
    }
}

template <typename Format>
void store_row(const float* __restrict acc, std::uint8_t* __restrict dst, int n) {
    for (int i = 0; i < 4 * n; ++i) Format::store(dst, i, acc[i]);
}

template <typename Visit>
void dispatch(ColorFormat format, Visit&& visit) {
    switch (format) {
        case ColorFormat::rgba8:
            visit(Rgba8{});
            return;
        case ColorFormat::rgba16f:
            visit(Rgba16f{});
            return;
        case ColorFormat::rgba32f:
            visit(Rgba32f{});
            return;
        case ColorFormat::none:
            return;
    }
}

// The rows of `region`, clearing those outside `box` and handing each
// row's part inside it to segment(y, x, n, scratch), with room for two
// rows of box.w float pixels in scratch.
template <typename Segment>
void for_box_rows(Image& destination, const PixelViewport& region, const PixelViewport& box,
                  int threads, Segment&& segment) {
    for_row_bands(region.h, threads, [&](int band_begin, int band_end) {
        std::vector<float> acc(8 * static_cast<std::size_t>(box.w));
        for (int y = region.y + band_begin; y < region.y + band_end; ++y) {
            const bool in_box = !box.empty() && y >= box.y && y < box.y + box.h;
            if (!in_box) {
                detail::fill_clear(destination, y, region.x, region.x + region.w);
                continue;
            }
            detail::fill_clear(destination, y, region.x, box.x);
            detail::fill_clear(destination, y, box.x + box.w, region.x + region.w);
            segment(y, box.x, box.w, acc.data());
        }
    });
}

void composite_rgba8(const std::vector<CompositeInput>& inputs, Image& destination,
                     const PixelViewport& region, const PixelViewport& box, int threads) {
    for_box_rows(destination, region, box, threads, [&](int y, int x, int n, float*) {
        std::uint8_t* out = detail::color_at(destination, x, y);
        const std::uint8_t* back = detail::color_at(*inputs[0].image, x, y);
        if (inputs.size() == 1) {
            std::memcpy(out, back, 4 * static_cast<std::size_t>(n));
            return;
        }
        over8(detail::color_at(*inputs[1].image, x, y), back, out, n);
        for (std::size_t i = 2; i < inputs.size(); ++i) {
            over8_in_place(detail::color_at(*inputs[i].image, x, y), out, n);
        }
    });
}

// Rows rgba16f in and out blend in registers where the CPU has AVX2 and
// F16C (over_half_avx). Other float rows blend in AVX2 where the CPU has
// it, their inputs converted in the same loop (over_row_avx); otherwise rgba16f rows are converted
// a row at a time (half_to_float_row and float_to_half_row use the CPU's conversions where it has
// them) and take the rgba32f path, as a value at a time the conversions cost several times the
// blend itself.
void composite_float(const std::vector<CompositeInput>& inputs, Image& destination,
                     const PixelViewport& region, const PixelViewport& box, int threads) {
#if defined(__x86_64__)
    constexpr std::size_t most_in_registers = 16;
    const bool all_half =
        has_avx2_f16c && destination.color_format == ColorFormat::rgba16f &&
        inputs.size() <= most_in_registers &&
        std::all_of(inputs.begin(), inputs.end(), [](const CompositeInput& input) {
            return input.image->color_format == ColorFormat::rgba16f;
        });
    if (all_half) {
        for_box_rows(destination, region, box, threads, [&](int y, int x, int n, float*) {
            std::array<const std::uint8_t*, most_in_registers> rows{};
            for (std::size_t i = 0; i < inputs.size(); ++i) {
                rows[i] = detail::color_at(*inputs[i].image, x, y);
            }
            std::uint8_t* out = detail::color_at(destination, x, y);
            const int done = over_half_avx(rows.data(), inputs.size(), out, n);
            over_half_scalar(rows.data(), inputs.size(), out, done, n);
        });
        return;
    }
#endif
    for_box_rows(destination, region, box, threads, [&](int y, int x, int n, float* acc) {
        float* converted = acc + 4 * static_cast<std::size_t>(box.w);
        const auto values = 4 * static_cast<std::size_t>(n);
        const Image& back = *inputs[0].image;
        if (back.color_format == ColorFormat::rgba16f) {
            half_to_float_row(detail::color_at(back, x, y), acc, values);
        } else {
            dispatch(back.color_format, [&](auto format) {
                load_row<decltype(format)>(detail::color_at(back, x, y), acc, n);
            });
        }
        for (std::size_t i = 1; i < inputs.size(); ++i) {
            const Image& image = *inputs[i].image;
            const std::uint8_t* color = detail::color_at(image, x, y);
            const bool half = image.color_format == ColorFormat::rgba16f;
            int done = 0;
#if defined(__x86_64__)
            if (has_avx2_f16c) done = over_row_avx(color, image.color_format, acc, n);
#endif
            const std::size_t from = static_cast<std::size_t>(done);
            color += from * bytes_per_pixel(image.color_format);
            if (half) {
                half_to_float_row(color, converted, 4 * (static_cast<std::size_t>(n) - from));
                over_row<Rgba32f>(reinterpret_cast<const std::uint8_t*>(converted), acc + 4 * from,
                                  n - done);
                continue;
            }
            dispatch(image.color_format, [&](auto format) {
                over_row<decltype(format)>(color, acc + 4 * from, n - done);
            });
        }
        std::uint8_t* out = detail::color_at(destination, x, y);
        if (destination.color_format == ColorFormat::rgba16f) {
            float_to_half_row(acc, out, values);
            return;
        }
        dispatch(destination.color_format,
                 [&](auto format) { store_row<decltype(format)>(acc, out, n); });
    });
}

// For one "over" of rgba8 onto rgba8 both accumulations round once: the
// exact value f + b * (255 - a) / 255 lies at least 1/510 of a step from a
// rounding boundary (its fraction is k / 255), far beyond float's error,
// so the integer kernel gives the float result bit for bit, faster.
bool two_rgba8(const std::vector<CompositeInput>& inputs, const Image& destination) {
    return inputs.size() <= 2 && destination.color_format == ColorFormat::rgba8 &&
           std::all_of(inputs.begin(), inputs.end(), [](const CompositeInput& input) {
               return input.image->color_format == ColorFormat::rgba8;
           });
}

bool transparent_black(const ClearValue& clear) {
    for (float c : clear.color) {
        if (c != 0.f) return false;
    }
    return true;
}

template <typename Pixel>
void for_pixels(Image& image, Pixel&& pixel) {
    const auto pixels = static_cast<std::size_t>(image.viewport.area());
    dispatch(image.color_format, [&](auto format) {
        using Format = decltype(format);
        const std::size_t bpp = bytes_per_pixel(image.color_format);
        for (std::size_t i = 0; i < pixels; ++i) {
            std::uint8_t* p = image.color.data() + i * bpp;
            float v[4];
            for (int c = 0; c < 4; ++c) v[c] = Format::load(p, c);
            pixel(v);
            for (int c = 0; c < 4; ++c) Format::store(p, c, v[c]);
        }
    });
}

}  // namespace

void composite_alpha(std::span<const CompositeInput> inputs, Image& destination,
                     const PixelViewport& region, Accumulation accumulation, int threads) {
    const auto sorted = detail::sorted_inputs(inputs, destination, region, "composite_alpha");
    if (!transparent_black(destination.clear)) {
        throw std::invalid_argument(
            "composite_alpha: the clear color must be transparent black, the identity of over");
    }
    if (destination.has_depth()) {
        throw std::invalid_argument(
            "composite_alpha: the destination has a depth buffer; alpha compositing yields none");
    }
    if (!destination.has_color()) {
        throw std::invalid_argument("composite_alpha: the destination has no color buffer");
    }
    for (const CompositeInput& input : sorted) {
        const Image& image = *input.image;
        const std::string name = "composite_alpha: input of order " + std::to_string(input.order);
        if (!image.has_color()) throw std::invalid_argument(name + " has no color");
        if (!image.premultiplied) {
            throw std::invalid_argument(name + " has straight alpha; premultiply it first");
        }
        if (accumulation == Accumulation::rgba8 && image.color_format != ColorFormat::rgba8) {
            throw std::invalid_argument(name + " is " + to_string(image.color_format) +
                                        "; 8-bit accumulation takes rgba8 inputs only");
        }
    }
    if (accumulation == Accumulation::rgba8 && destination.color_format != ColorFormat::rgba8) {
        throw std::invalid_argument(std::string("composite_alpha: destination is ") +
                                    to_string(destination.color_format) +
                                    "; 8-bit accumulation writes rgba8 only");
    }
    destination.premultiplied = true;
    if (region.empty()) return;
    const PixelViewport box = detail::union_roi(sorted, region);
    if (accumulation == Accumulation::rgba8 || two_rgba8(sorted, destination)) {
        composite_rgba8(sorted, destination, region, box, threads);
    } else {
        composite_float(sorted, destination, region, box, threads);
    }
    detail::update_destination_roi(destination, region, box);
}

void composite_alpha(std::span<const CompositeInput> inputs, Image& destination,
                     Accumulation accumulation, int threads) {
    composite_alpha(inputs, destination, destination.viewport, accumulation, threads);
}

void premultiply(Image& image) {
    validate(image, "premultiply");
    if (!image.premultiplied) {
        if (image.color_format == ColorFormat::rgba8) {
            const auto pixels = static_cast<std::size_t>(image.viewport.area());
            for (std::size_t i = 0; i < pixels; ++i) {
                std::uint8_t* p = image.color.data() + 4 * i;
                for (int c = 0; c < 3; ++c) {
                    p[c] =
                        static_cast<std::uint8_t>(div255(static_cast<std::uint16_t>(p[c] * p[3])));
                }
            }
        } else {
            for_pixels(image, [](float* v) {
                for (int c = 0; c < 3; ++c) v[c] *= v[3];
            });
        }
    }
    image.premultiplied = true;
}

void unpremultiply(Image& image) {
    validate(image, "unpremultiply");
    if (image.premultiplied) {
        if (image.color_format == ColorFormat::rgba8) {
            const auto pixels = static_cast<std::size_t>(image.viewport.area());
            for (std::size_t i = 0; i < pixels; ++i) {
                std::uint8_t* p = image.color.data() + 4 * i;
                const unsigned a = p[3];
                for (int c = 0; c < 3; ++c) {
                    const unsigned straight = a == 0 ? 0u : (p[c] * 255u + a / 2) / a;
                    p[c] = static_cast<std::uint8_t>(straight > 255u ? 255u : straight);
                }
            }
        } else {
            for_pixels(image, [](float* v) {
                for (int c = 0; c < 3; ++c) v[c] = v[3] == 0.f ? 0.f : v[c] / v[3];
            });
        }
    }
    image.premultiplied = false;
}

}  // namespace tessera::composite
