// Vectorization (GCC 12, -O3, baseline x86-64; check with
// -fopt-info-vec-optimized): both XOR-OR loops of chunk_difference
// vectorize for every word type; the scalar scans only run inside a chunk
// already known to hold a differing pixel.
#include "tessera/composite/roi.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "tessera/composite/row_parallel.hpp"

namespace tessera::composite {

namespace {

// A buffer seen as rows of fixed-size words; a pixel is `words` words.
// Comparing words rather than floats keeps NaN and -0.0 distinct from the
// clear value, which is the definition of the region of interest.
template <typename Word>
struct Plane {
    const Word* data;
    int width;  // in pixels
    int words;  // words per pixel
    const Word* clear;
    std::size_t stride;  // words from one row to the next

    const Word* row(int y) const { return data + static_cast<std::size_t>(y) * stride; }
};

// The part of an image's plane inside `within`, as a plane of its own.
template <typename Word>
Plane<Word> part(const Word* data, int image_width, int words, const Word* clear,
                 const PixelViewport& within) {
    const std::size_t stride = static_cast<std::size_t>(image_width) * std::size_t(words);
    return {data + static_cast<std::size_t>(within.y) * stride +
                static_cast<std::size_t>(within.x) * std::size_t(words),
            within.w, words, clear, stride};
}

// Chunks let the XOR-OR reduction vectorize while still stopping early.
constexpr int chunk = 64;

template <typename Word>
bool differs(const Plane<Word>& p, const Word* row, int x) {
    Word acc = 0;
    for (int k = 0; k < p.words; ++k) acc |= row[x * p.words + k] ^ p.clear[k];
    return acc != 0;
}

template <typename Word>
Word chunk_difference(const Plane<Word>& p, const Word* row, int from, int to) {
    Word acc = 0;
    const int words = p.words;
    if (words == 1) {
        const Word c = p.clear[0];
        for (int i = from; i < to; ++i) acc |= row[i] ^ c;
    } else {
        for (int i = from * words; i < to * words; ++i) acc |= row[i] ^ p.clear[i % words];
    }
    return acc;
}

// First pixel in [from, to) that differs, or `to`.
template <typename Word>
int first_differing(const Plane<Word>& p, const Word* row, int from, int to) {
    for (int x = from; x < to; x += chunk) {
        const int end = std::min(x + chunk, to);
        if (chunk_difference(p, row, x, end) != 0) {
            for (int i = x; i < end; ++i) {
                if (differs(p, row, i)) return i;
            }
        }
    }
    return to;
}

// Last pixel in [from, to) that differs, or from - 1.
template <typename Word>
int last_differing(const Plane<Word>& p, const Word* row, int from, int to) {
    for (int x = to; x > from; x -= chunk) {
        const int begin = std::max(x - chunk, from);
        if (chunk_difference(p, row, begin, x) != 0) {
            for (int i = x - 1; i >= begin; --i) {
                if (differs(p, row, i)) return i;
            }
        }
    }
    return from - 1;
}

// `known` grown by the differing pixels of rows [y_begin, y_end). Rows
// below and above the box are scanned whole until one differs; every row
// of the box after that only in the margins left and right of it, so a
// plane scanned after another reads little beyond the first one's box.
template <typename Word>
PixelViewport band_box(const Plane<Word>& p, int y_begin, int y_end, const PixelViewport& known) {
    const int w = p.width;
    int x0 = w;
    int x1 = -1;
    int y0 = y_end;
    int y1 = y_end - 1;
    const PixelViewport start = intersect(known, {0, y_begin, w, y_end - y_begin});
    if (!start.empty()) {
        x0 = start.x;
        x1 = start.x + start.w - 1;
        y0 = start.y;
        y1 = start.y + start.h - 1;
    }
    auto take_row = [&](int y, int first) {
        x0 = std::min(x0, first);
        x1 = std::max(x1, last_differing(p, p.row(y), first, w));
    };
    const int below = y0;
    for (int y = y_begin; y < below; ++y) {
        const int first = first_differing(p, p.row(y), 0, w);
        if (first < w) {
            take_row(y, first);
            y0 = y;
            if (start.empty()) y1 = y;
            break;
        }
    }
    if (x1 < x0) return {};
    for (int y = y_end - 1; y > y1; --y) {
        const int first = first_differing(p, p.row(y), 0, w);
        if (first < w) {
            take_row(y, first);
            y1 = y;
            break;
        }
    }
    for (int y = y0; y <= y1; ++y) {
        const Word* row = p.row(y);
        x0 = first_differing(p, row, 0, x0);
        x1 = std::max(x1, last_differing(p, row, x1 + 1, w));
    }
    return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

template <typename Word>
PixelViewport plane_box(const Plane<Word>& p, int height, int threads,
                        const PixelViewport& known = {}) {
    PixelViewport box = known;
    std::mutex mutex;
    for_row_bands(height, threads, [&](int y_begin, int y_end) {
        const PixelViewport band = band_box(p, y_begin, y_end, known);
        const std::scoped_lock lock(mutex);
        box = unite(box, band);
    });
    return box;
}

}  // namespace

PixelViewport unite(const PixelViewport& a, const PixelViewport& b) {
    if (a.empty()) return b.empty() ? PixelViewport{} : b;
    if (b.empty()) return a;
    const int x0 = std::min(a.x, b.x);
    const int y0 = std::min(a.y, b.y);
    const int x1 = std::max(a.x + a.w, b.x + b.w);
    const int y1 = std::max(a.y + a.h, b.y + b.h);
    return {x0, y0, x1 - x0, y1 - y0};
}

PixelViewport intersect(const PixelViewport& a, const PixelViewport& b) {
    const int x0 = std::max(a.x, b.x);
    const int y0 = std::max(a.y, b.y);
    const int x1 = std::min(a.x + a.w, b.x + b.w);
    const int y1 = std::min(a.y + a.h, b.y + b.h);
    if (x1 <= x0 || y1 <= y0) return {};
    return {x0, y0, x1 - x0, y1 - y0};
}

PixelViewport detect_roi(const Image& image, int threads) {
    return detect_roi(image, {0, 0, image.viewport.w, image.viewport.h}, threads);
}

PixelViewport detect_roi(const Image& image, const PixelViewport& within, int threads) {
    validate(image, "detect_roi");
    const int w = image.viewport.w;
    if (within.empty()) return {};
    if (within.x < 0 || within.y < 0 || within.x + within.w > w ||
        within.y + within.h > image.viewport.h) {
        throw std::invalid_argument("detect_roi: region [" + std::to_string(within.x) + " " +
                                    std::to_string(within.y) + " " + std::to_string(within.w) +
                                    " " + std::to_string(within.h) + "] leaves the image of size " +
                                    std::to_string(w) + "x" + std::to_string(image.viewport.h));
    }
    const int h = within.h;
    PixelViewport box;
    if (image.has_color()) {
        const auto bytes = clear_color_bytes(image.color_format, image.clear);
        switch (image.color_format) {
            case ColorFormat::rgba8: {
                std::uint32_t clear;
                std::memcpy(&clear, bytes.data(), 4);
                box = plane_box(part(reinterpret_cast<const std::uint32_t*>(image.color.data()), w,
                                     1, &clear, within),
                                h, threads);
                break;
            }
            case ColorFormat::rgba16f:
            case ColorFormat::rgba32f: {
                std::uint64_t clear[2];
                std::memcpy(clear, bytes.data(), 16);
                const int words = image.color_format == ColorFormat::rgba16f ? 1 : 2;
                box = plane_box(part(reinterpret_cast<const std::uint64_t*>(image.color.data()), w,
                                     words, clear, within),
                                h, threads);
                break;
            }
            case ColorFormat::none:
                break;
        }
    }
    if (image.has_depth()) {
        const auto clear = std::bit_cast<std::uint32_t>(image.clear.depth);
        // Only what lies outside the color's box is left to find.
        box = plane_box(
            part(reinterpret_cast<const std::uint32_t*>(image.depth.data()), w, 1, &clear, within),
            h, threads, box);
    }
    if (box.empty()) return {};
    return {box.x + within.x, box.y + within.y, box.w, box.h};
}

void update_roi(Image& image, int threads) { image.roi = detect_roi(image, threads); }

void update_roi(Image& image, const PixelViewport& within, int threads) {
    image.roi = detect_roi(image, within, threads);
}

namespace {

// Sets the pixels of a plane (`units` values per pixel) inside `within`
// but outside `roi` to `pattern`, row by row from one row of the pattern.
template <typename T>
void clear_outside(T* plane, const PixelViewport& v, const PixelViewport& roi,
                   const PixelViewport& within, std::size_t units, const T* pattern) {
    const auto width = static_cast<std::size_t>(v.w) * units;
    std::vector<T> row(width);
    for (std::size_t x = 0; x < width; x += units) std::copy_n(pattern, units, &row[x]);
    const auto from = static_cast<std::size_t>(within.x) * units;
    const auto to = static_cast<std::size_t>(within.x + within.w) * units;
    const auto left = std::clamp(static_cast<std::size_t>(roi.x) * units, from, to);
    const auto right = std::clamp(static_cast<std::size_t>(roi.x + roi.w) * units, left, to);
    for (int y = within.y; y < within.y + within.h; ++y) {
        T* line = plane + static_cast<std::size_t>(y) * width;
        if (roi.empty() || y < roi.y || y >= roi.y + roi.h) {
            std::copy(row.begin() + std::ptrdiff_t(from), row.begin() + std::ptrdiff_t(to),
                      line + from);
            continue;
        }
        std::copy(row.begin() + std::ptrdiff_t(from), row.begin() + std::ptrdiff_t(left),
                  line + from);
        std::copy(row.begin() + std::ptrdiff_t(right), row.begin() + std::ptrdiff_t(to),
                  line + right);
    }
}

}  // namespace

void clear_outside_roi(Image& image) {
    clear_outside_roi(image, {0, 0, image.viewport.w, image.viewport.h});
}

void clear_outside_roi(Image& image, const PixelViewport& within) {
    const PixelViewport& v = image.viewport;
    const PixelViewport part = intersect(within, {0, 0, v.w, v.h});
    const PixelViewport& roi = image.roi;
    if (part.empty() || (!roi.empty() && intersect(roi, part) == part)) return;
    if (image.has_color()) {
        const auto pattern = clear_color_bytes(image.color_format, image.clear);
        clear_outside(image.color.data(), v, roi, part, bytes_per_pixel(image.color_format),
                      pattern.data());
    }
    if (image.has_depth()) clear_outside(image.depth.data(), v, roi, part, 1, &image.clear.depth);
}

}  // namespace tessera::composite
