// Vectorization (GCC 12, -O3, baseline x86-64; check with
// -fopt-info-vec-optimized): the loops in depth_pair and depth_update
// vectorize for every color word type; the NaN rule is written with
// bitwise operators and the color picked through a mask, so both stay
// branch-free.
#include "tessera/composite/depth_composite.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "composite_inputs.hpp"
#include "sparse_runs.hpp"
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

// Calls f.template operator()<Word, Words>() with the words that hold one
// pixel of `format`'s color (Words = 0: no color).
template <typename F>
void with_color_words(ColorFormat format, F&& f) {
    switch (format) {
        case ColorFormat::none:
            f.template operator()<std::uint32_t, 0>();
            break;
        case ColorFormat::rgba8:
            f.template operator()<std::uint32_t, 1>();
            break;
        case ColorFormat::rgba16f:
            f.template operator()<std::uint64_t, 1>();
            break;
        case ColorFormat::rgba32f:
            f.template operator()<std::uint64_t, 2>();
            break;
    }
}

bool carries_depth(const Image& image) { return image.has_depth(); }
bool carries_depth(const SparseImage& image) { return image.depth; }

// The inputs sorted and checked, with depth and the destination's color.
template <typename Input>
std::vector<Input> depth_inputs(std::span<const Input> inputs, const Image& destination,
                                const PixelViewport& region) {
    auto sorted = detail::sorted_inputs(inputs, destination, region, "composite_depth");
    if (!destination.has_depth() && !region.empty()) {
        throw std::invalid_argument("composite_depth: destination has no depth buffer");
    }
    for (const Input& input : sorted) {
        const auto& image = *input.image;
        const std::string name = "composite_depth: input of order " + std::to_string(input.order);
        if (!carries_depth(image) && !region.empty()) {
            throw std::invalid_argument(name + " has no depth buffer");
        }
        if (image.color_format != destination.color_format) {
            throw std::invalid_argument(name + " has " + to_string(image.color_format) +
                                        " color, the destination " +
                                        to_string(destination.color_format));
        }
    }
    return sorted;
}

// Whether a pixel of `region` lies behind the clear depth, where an
// inactive pixel, the clear value, would win over it. Outside the
// destination's region of interest its pixels hold the clear depth, which
// is not behind itself, so only the part inside is read: a composite of
// sparse inputs runs this on every frame, over the whole region.
bool behind_clear(const Image& destination, const PixelViewport& region) {
    const float clear = destination.clear.depth;
    const PixelViewport part = intersect(detail::roi_in_channel(destination), region);
    for (int y = part.y; y < part.y + part.h; ++y) {
        const float* d = detail::depth_at(destination, part.x, y);
        // nearer(clear, d): d beyond it, or NaN (depth_inputs refuses a
        // clear depth of NaN, which equals no other).
        int behind = 0;
        for (int x = 0; x < part.w; ++x) behind |= static_cast<int>(!(d[x] <= clear));
        if (behind != 0) return true;
    }
    return false;
}

template <typename Word, int Words>
void composite_sparse(const std::vector<SparseInput>& inputs, Image& destination,
                      const PixelViewport& region) {
    const std::size_t bpp = sizeof(Word) * Words;
    for (const SparseInput& input : inputs) {
        const SparseImage& image = *input.image;
        const PixelViewport& v = image.viewport;
        detail::for_each_segment(image, [&](int y, int x0, int x1, bool active, std::size_t index) {
            const int cy = v.y + y;
            if (!active || cy < region.y || cy >= region.y + region.h) return;
            const int from = std::max(v.x + x0, region.x);
            const int to = std::min(v.x + x1, region.x + region.w);
            if (to <= from) return;
            const std::size_t first = index + static_cast<std::size_t>(from - (v.x + x0));
            depth_update<Word, Words>(
                detail::depth_at(destination, from, cy),
                reinterpret_cast<Word*>(detail::color_at(destination, from, cy)),
                image.depth_values.data() + first,
                reinterpret_cast<const Word*>(image.color.data() + first * bpp), to - from);
        });
    }
}

// The same composite over the expanded inputs, for a destination with
// pixels behind the clear depth.
void composite_expanded(const std::vector<SparseInput>& inputs, Image& destination,
                        const PixelViewport& region) {
    if (inputs.front().order == std::numeric_limits<int>::min()) {
        throw std::invalid_argument(
            "composite_depth: a sparse input has the lowest order, which the destination takes");
    }
    std::vector<Image> dense;
    dense.reserve(inputs.size() + 1);
    std::vector<CompositeInput> all;
    for (const SparseInput& input : inputs) {
        dense.push_back(to_dense(*input.image));
        all.push_back({&dense.back(), input.order});
    }
    dense.push_back(destination);
    all.push_back({&dense.back(), inputs.front().order - 1});
    composite_depth(all, destination, region);
}

}  // namespace

void composite_depth(std::span<const CompositeInput> inputs, Image& destination,
                     const PixelViewport& region, int threads) {
    const auto sorted = depth_inputs(inputs, destination, region);
    if (region.empty()) return;
    const PixelViewport box = detail::union_roi(sorted, region);
    with_color_words(destination.color_format, [&]<typename Word, int Words>() {
        composite_rows<Word, Words>(sorted, destination, region, box, threads);
    });
    detail::update_destination_roi(destination, region, box);
}

void composite_depth(std::span<const CompositeInput> inputs, Image& destination, int threads) {
    composite_depth(inputs, destination, destination.viewport, threads);
}

void composite_depth(std::span<const SparseInput> inputs, Image& destination,
                     const PixelViewport& region) {
    const auto sorted = depth_inputs(inputs, destination, region);
    if (region.empty()) return;
    if (behind_clear(destination, region)) {
        composite_expanded(sorted, destination, region);
        return;
    }
    with_color_words(destination.color_format, [&]<typename Word, int Words>() {
        composite_sparse<Word, Words>(sorted, destination, region);
    });
    // Every winner is active (an inactive pixel wins nothing here), so the
    // composite's active pixels lie in the inputs' regions and the
    // destination's own.
    PixelViewport box = intersect(detail::roi_in_channel(destination), region);
    for (const SparseInput& input : sorted) {
        box = unite(box, intersect(detail::roi_in_channel(*input.image), region));
    }
    detail::update_destination_roi(destination, region, box);
}

}  // namespace tessera::composite
