// Vectorization (GCC 12, -O3, baseline x86-64; check with
// -fopt-info-vec-optimized): the loops in depth_pair and depth_update
// vectorize for every color word type; the NaN rule is written with
// bitwise operators and the color picked through a mask, so both stay
// branch-free.
#include "tessera/composite/depth_composite.hpp"

#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "composite_inputs.hpp"
#include "tessera/composite/row_parallel.hpp"

namespace tessera::composite {

namespace {

// Whether depth b beats depth a held by an input of lower order: strictly
// nearer, or a number where a is NaN.
inline bool nearer(float b, float a) { return (b < a) | ((a != a) & (b == b)); }

// One pixel's color as Words words; Words = 0 for depth-only images.
template <typename Word, int Words>
void depth_pair(const float* __restrict da, const Word* __restrict ca, const float* __restrict db,
                const Word* __restrict cb, float* __restrict dout, Word* __restrict cout, int n) {
    for (int x = 0; x < n; ++x) {
        const float a = da[x];
        const float b = db[x];
        const bool take = nearer(b, a);
        dout[x] = take ? b : a;
        const Word mask = static_cast<Word>(0) - static_cast<Word>(take);
        for (int k = 0; k < Words; ++k) {
            cout[x * Words + k] = (cb[x * Words + k] & mask) | (ca[x * Words + k] & ~mask);
        }
    }
}

template <typename Word, int Words>
void depth_update(float* __restrict dout, Word* __restrict cout, const float* __restrict db,
                  const Word* __restrict cb, int n) {
    for (int x = 0; x < n; ++x) {
        const float a = dout[x];
        const float b = db[x];
        const bool take = nearer(b, a);
        dout[x] = take ? b : a;
        const Word mask = static_cast<Word>(0) - static_cast<Word>(take);
        for (int k = 0; k < Words; ++k) {
            cout[x * Words + k] = (cb[x * Words + k] & mask) | (cout[x * Words + k] & ~mask);
        }
    }
}

template <typename Word, int Words>
void composite_rows(const std::vector<CompositeInput>& inputs, Image& destination,
                    const PixelViewport& region, const PixelViewport& box, int threads) {
    const auto words = [](const Image& image, int x, int y) {
        return reinterpret_cast<const Word*>(detail::color_at(image, x, y));
    };
    for_row_bands(region.h, threads, [&](int band_begin, int band_end) {
        for (int y = region.y + band_begin; y < region.y + band_end; ++y) {
            const bool in_box = !box.empty() && y >= box.y && y < box.y + box.h;
            if (!in_box) {
                detail::fill_clear(destination, y, region.x, region.x + region.w);
                continue;
            }
            detail::fill_clear(destination, y, region.x, box.x);
            detail::fill_clear(destination, y, box.x + box.w, region.x + region.w);
            const int x = box.x;
            const int n = box.w;
            float* dout = detail::depth_at(destination, x, y);
            Word* cout = reinterpret_cast<Word*>(detail::color_at(destination, x, y));
            const Image& first = *inputs[0].image;
            if (inputs.size() == 1) {
                std::memcpy(dout, detail::depth_at(first, x, y), sizeof(float) * n);
                if (Words > 0) std::memcpy(cout, words(first, x, y), sizeof(Word) * Words * n);
                continue;
            }
            const Image& second = *inputs[1].image;
            depth_pair<Word, Words>(detail::depth_at(first, x, y), words(first, x, y),
                                    detail::depth_at(second, x, y), words(second, x, y), dout, cout,
                                    n);
            for (std::size_t i = 2; i < inputs.size(); ++i) {
                const Image& next = *inputs[i].image;
                depth_update<Word, Words>(dout, cout, detail::depth_at(next, x, y),
                                          words(next, x, y), n);
            }
        }
    });
}

}  // namespace

void composite_depth(std::span<const CompositeInput> inputs, Image& destination,
                     const PixelViewport& region, int threads) {
    const auto sorted = detail::sorted_inputs(inputs, destination, region, "composite_depth");
    if (!destination.has_depth() && !region.empty()) {
        throw std::invalid_argument("composite_depth: destination has no depth buffer");
    }
    for (const CompositeInput& input : sorted) {
        const Image& image = *input.image;
        if (!image.has_depth() && !region.empty()) {
            throw std::invalid_argument("composite_depth: input of order " +
                                        std::to_string(input.order) + " has no depth buffer");
        }
        if (image.color_format != destination.color_format) {
            throw std::invalid_argument("composite_depth: input of order " +
                                        std::to_string(input.order) + " has " +
                                        to_string(image.color_format) + " color, the destination " +
                                        to_string(destination.color_format));
        }
    }
    if (region.empty()) return;
    const PixelViewport box = detail::union_roi(sorted, region);
    switch (destination.color_format) {
        case ColorFormat::none:
            composite_rows<std::uint32_t, 0>(sorted, destination, region, box, threads);
            break;
        case ColorFormat::rgba8:
            composite_rows<std::uint32_t, 1>(sorted, destination, region, box, threads);
            break;
        case ColorFormat::rgba16f:
            composite_rows<std::uint64_t, 1>(sorted, destination, region, box, threads);
            break;
        case ColorFormat::rgba32f:
            composite_rows<std::uint64_t, 2>(sorted, destination, region, box, threads);
            break;
    }
    detail::update_destination_roi(destination, region, box);
}

void composite_depth(std::span<const CompositeInput> inputs, Image& destination, int threads) {
    composite_depth(inputs, destination, destination.viewport, threads);
}

}  // namespace tessera::composite
