// Vectorization (GCC 12, -O3, baseline x86-64): mark_row's XOR-OR loop
// vectorizes for every word type; the runs are then read off the marks
// eight at a time, so a long run costs a compare per eight pixels.
#include "tessera/composite/sparse_image.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "composite_inputs.hpp"
#include "pixel_rows.hpp"
#include "sparse_runs.hpp"

namespace tessera::composite {

namespace {

// Pixels of one row of an image, seen as words so that NaN and -0.0 differ
// from the clear value as they do for the region of interest.
struct RowSource {
    const std::uint8_t* color = nullptr;
    std::size_t color_bytes = 0;  // per pixel
    const float* depth = nullptr;
};

// marks[x] = 1 where pixel x of the row differs from the clear value, else 0.
template <typename Word, int Words>
void mark_words(const Word* __restrict color, const std::uint32_t* __restrict depth,
                const Word* clear_color, std::uint32_t clear_depth, int n,
                std::uint8_t* __restrict marks) {
    Word c[Words > 0 ? Words : 1];
    for (int k = 0; k < Words; ++k) c[k] = clear_color[k];
    for (int x = 0; x < n; ++x) {
        Word acc = 0;
        for (int k = 0; k < Words; ++k) acc |= color[x * Words + k] ^ c[k];
        const std::uint32_t d = depth ? depth[x] ^ clear_depth : 0u;
        marks[x] = static_cast<std::uint8_t>((acc != 0) | (d != 0));
    }
}

class Marker {
public:
    explicit Marker(const Image& image)
        : bpp_(bytes_per_pixel(image.color_format)),
          clear_(clear_color_bytes(image.color_format, image.clear)) {
        std::memcpy(&clear_depth_, &image.clear.depth, sizeof clear_depth_);
    }

    // Marks columns [x0, x0 + n) of image row y (relative to the viewport).
    void mark(const Image& image, int x0, int y, int n, std::uint8_t* marks) const {
        const std::size_t at =
            static_cast<std::size_t>(y) * static_cast<std::size_t>(image.viewport.w) +
            static_cast<std::size_t>(x0);
        const auto* depth = image.has_depth()
                                ? reinterpret_cast<const std::uint32_t*>(image.depth.data() + at)
                                : nullptr;
        const std::uint8_t* color = image.color.data() + at * bpp_;
        switch (bpp_) {
            case 0:
                mark_words<std::uint32_t, 0>(nullptr, depth, nullptr, clear_depth_, n, marks);
                break;
            case 4:
                mark_words<std::uint32_t, 1>(reinterpret_cast<const std::uint32_t*>(color), depth,
                                             words<std::uint32_t>(), clear_depth_, n, marks);
                break;
            case 8:
                mark_words<std::uint64_t, 1>(reinterpret_cast<const std::uint64_t*>(color), depth,
                                             words<std::uint64_t>(), clear_depth_, n, marks);
                break;
            default:
                mark_words<std::uint64_t, 2>(reinterpret_cast<const std::uint64_t*>(color), depth,
                                             words<std::uint64_t>(), clear_depth_, n, marks);
                break;
        }
    }

private:
    template <typename Word>
    const Word* words() const {
        return reinterpret_cast<const Word*>(clear_.data());
    }

    std::size_t bpp_;
    alignas(8) std::array<std::uint8_t, 16> clear_;
    std::uint32_t clear_depth_ = 0;
};

// The end of the run of marks equal to marks[from] that starts at from.
int run_end(const std::uint8_t* marks, int from, int n) {
    const std::uint8_t value = marks[from];
    const std::uint64_t same = value ? 0x0101010101010101ull : 0;
    int end = from + 1;
    for (; end + 8 <= n; end += 8) {
        std::uint64_t block;
        std::memcpy(&block, marks + end, sizeof block);
        if (block != same) break;
    }
    while (end < n && marks[end] == value) ++end;
    return end;
}

// Appends (inactive, active) pairs, merging pieces of a kind that follow
// one another and splitting counts past what a run holds.
class RunWriter {
public:
    explicit RunWriter(std::vector<std::uint32_t>& runs) : runs_(runs) {}

    void add(bool active, std::uint64_t count) {
        if (active) {
            active_ += count;
            return;
        }
        if (active_ > 0) flush();
        inactive_ += count;
    }

    void finish() {
        if (inactive_ > 0 || active_ > 0) flush();
    }

private:
    void flush() {
        constexpr std::uint64_t most = std::numeric_limits<std::uint32_t>::max();
        for (; inactive_ > most; inactive_ -= most) push(most, 0);
        for (; active_ > most; active_ -= most, inactive_ = 0) push(inactive_, most);
        push(inactive_, active_);
        inactive_ = active_ = 0;
    }
    void push(std::uint64_t inactive, std::uint64_t active) {
        runs_.push_back(static_cast<std::uint32_t>(inactive));
        runs_.push_back(static_cast<std::uint32_t>(active));
    }

    std::vector<std::uint32_t>& runs_;
    std::uint64_t inactive_ = 0;
    std::uint64_t active_ = 0;
};

SparseImage empty_like(const Image& image) {
    SparseImage sparse;
    sparse.viewport = image.viewport;
    sparse.color_format = image.color_format;
    sparse.premultiplied = image.premultiplied;
    sparse.depth = image.has_depth();
    sparse.clear = image.clear;
    sparse.roi = image.roi.empty() ? PixelViewport{} : image.roi;
    return sparse;
}

// What a pixel of the region of interest costs as rows: its color and depth.
std::size_t pixel_bytes(const Image& image) {
    return bytes_per_pixel(image.color_format) + (image.has_depth() ? sizeof(float) : 0);
}

// Whether `active` pixels in `runs` runs, of a region of `pixels` pixels of
// `bpp` bytes each, are worth keeping sparse.
bool worth_it(std::uint64_t active, std::uint64_t runs, std::uint64_t pixels, std::size_t bpp,
              const SparseWorth& worth) {
    const double sparse = static_cast<double>(active) * static_cast<double>(bpp) +
                          static_cast<double>(runs) * 2. * sizeof(std::uint32_t);
    if (sparse > worth.max_share * static_cast<double>(pixels) * static_cast<double>(bpp)) {
        return false;
    }
    return runs == 0 || static_cast<double>(active) >= worth.min_run * static_cast<double>(runs);
}

// Whether every eighth row of the region of interest says it is not worth
// it. A run that crosses rows counts on each, which errs towards rows.
bool sample_refuses(const Image& image, const Marker& marker, const SparseWorth& worth) {
    constexpr int step = 8;
    const PixelViewport& roi = image.roi;
    if (roi.h < 4 * step) return false;
    std::vector<std::uint8_t> marks(static_cast<std::size_t>(roi.w));
    std::uint64_t active = 0;
    std::uint64_t runs = 0;
    std::uint64_t seen = 0;
    for (int y = roi.y + step / 2; y < roi.y + roi.h; y += step) {
        marker.mark(image, roi.x, y, roi.w, marks.data());
        for (int x = 0; x < roi.w;) {
            const int end = run_end(marks.data(), x, roi.w);
            if (marks[static_cast<std::size_t>(x)] != 0) {
                active += static_cast<std::uint64_t>(end - x);
                ++runs;
            }
            x = end;
        }
        seen += static_cast<std::uint64_t>(roi.w);
    }
    return !worth_it(active, runs, seen, pixel_bytes(image), worth);
}

SparseImage scan(const Image& image, const Marker& marker) {
    SparseImage sparse = empty_like(image);
    const PixelViewport& roi = sparse.roi;
    if (roi.empty()) return sparse;
    const std::size_t bpp = bytes_per_pixel(image.color_format);
    // Reserved, not touched: pages the active pixels never reach are never
    // committed, and the copies never grow a buffer.
    std::vector<std::uint8_t> color;
    std::vector<float> depth;
    const auto area = static_cast<std::size_t>(roi.area());
    color.reserve(area * bpp);
    if (sparse.depth) depth.reserve(area);
    std::vector<std::uint8_t> marks(static_cast<std::size_t>(roi.w));
    RunWriter runs(sparse.runs);
    for (int y = roi.y; y < roi.y + roi.h; ++y) {
        marker.mark(image, roi.x, y, roi.w, marks.data());
        const std::size_t row =
            static_cast<std::size_t>(y) * static_cast<std::size_t>(image.viewport.w) +
            static_cast<std::size_t>(roi.x);
        for (int x = 0; x < roi.w;) {
            const int end = run_end(marks.data(), x, roi.w);
            const auto count = static_cast<std::size_t>(end - x);
            if (marks[static_cast<std::size_t>(x)] != 0) {
                const std::size_t first = row + static_cast<std::size_t>(x);
                if (bpp > 0) {
                    const std::uint8_t* from = image.color.data() + first * bpp;
                    color.insert(color.end(), from, from + count * bpp);
                }
                if (sparse.depth) {
                    const float* from = image.depth.data() + first;
                    depth.insert(depth.end(), from, from + count);
                }
            }
            runs.add(marks[static_cast<std::size_t>(x)] != 0, count);
            x = end;
        }
    }
    runs.finish();
    sparse.color = std::move(color);
    sparse.depth_values = std::move(depth);
    return sparse;
}

}  // namespace

std::size_t SparseImage::active_pixels() const {
    std::size_t active = 0;
    for (std::size_t r = 1; r < runs.size(); r += 2) active += runs[r];
    return active;
}

SparseImage to_sparse(const Image& image) {
    validate(image, "to_sparse");
    return scan(image, Marker(image));
}

std::optional<SparseImage> to_sparse(const Image& image, const SparseWorth& worth) {
    validate(image, "to_sparse");
    if (!(worth.max_share >= 0.) || !std::isfinite(worth.max_share) || !(worth.min_run >= 0.) ||
        !std::isfinite(worth.min_run)) {
        throw std::invalid_argument("to_sparse: max_share " + std::to_string(worth.max_share) +
                                    " and min_run " + std::to_string(worth.min_run) +
                                    ", expected finite values >= 0");
    }
    const Marker marker(image);
    if (sample_refuses(image, marker, worth)) return std::nullopt;
    SparseImage sparse = scan(image, marker);
    const auto pixels = static_cast<std::uint64_t>(sparse.roi.empty() ? 0 : sparse.roi.area());
    std::uint64_t active_runs = 0;
    for (std::size_t r = 1; r < sparse.runs.size(); r += 2) active_runs += sparse.runs[r] > 0;
    if (!worth_it(sparse.active_pixels(), active_runs, pixels, pixel_bytes(image), worth)) {
        return std::nullopt;
    }
    return sparse;
}

void to_dense(const SparseImage& sparse, Image& image) {
    validate(sparse, "to_dense");
    const auto pixels = static_cast<std::size_t>(sparse.viewport.area());
    const std::size_t bpp = bytes_per_pixel(sparse.color_format);
    const PixelViewport& v = sparse.viewport;
    // Where `image` may differ from the clear value now: where it holds an
    // image of this size, format and clear value in buffers of its own, by
    // Image's contract only its region of interest; else anywhere. Only
    // there are inactive pixels cleared: a frame decoded into the buffers
    // of the one before writes its background once, not on every frame.
    const bool known =
        image.viewport.w == v.w && image.viewport.h == v.h &&
        image.color_format == sparse.color_format && image.has_depth() == sparse.depth &&
        image.clear == sparse.clear && !image.color.borrowed() && !image.depth.borrowed() &&
        image.color.size() == pixels * bpp && image.depth.size() == (sparse.depth ? pixels : 0);
    const PixelViewport dirty = known ? image.roi : PixelViewport{0, 0, v.w, v.h};
    image.viewport = sparse.viewport;
    image.color_format = sparse.color_format;
    image.premultiplied = sparse.premultiplied;
    image.clear = sparse.clear;
    image.roi = sparse.roi;
    // A buffer lent by the last frame goes, not copied to be resized.
    drop_borrowed(image);
    image.color.resize(pixels * bpp);
    if (sparse.depth) {
        image.depth.resize(pixels);
    } else {
        image.depth.clear();
    }
    const PixelViewport& roi = sparse.roi;
    // Rows are written in viewport coordinates: the helpers take channel
    // ones.
    auto fill = [&](int y, int x0, int x1) {
        if (y < dirty.y || y >= dirty.y + dirty.h) return;
        x0 = std::max(x0, dirty.x);
        x1 = std::min(x1, dirty.x + dirty.w);
        if (x0 < x1) detail::fill_clear(image, v.y + y, v.x + x0, v.x + x1);
    };
    for (int y = 0; y < v.h; ++y) {
        if (roi.empty() || y < roi.y || y >= roi.y + roi.h) {
            fill(y, 0, v.w);
        } else {
            fill(y, 0, roi.x);
            fill(y, roi.x + roi.w, v.w);
        }
    }
    detail::for_each_segment(sparse, [&](int y, int x0, int x1, bool active, std::size_t index) {
        if (!active) {
            fill(y, x0, x1);
            return;
        }
        const auto count = static_cast<std::size_t>(x1 - x0);
        const std::size_t at =
            static_cast<std::size_t>(y) * static_cast<std::size_t>(v.w) + std::size_t(x0);
        if (bpp > 0) {
            std::memcpy(image.color.data() + at * bpp, sparse.color.data() + index * bpp,
                        count * bpp);
        }
        if (sparse.depth) {
            std::memcpy(image.depth.data() + at, sparse.depth_values.data() + index,
                        count * sizeof(float));
        }
    });
}

Image to_dense(const SparseImage& sparse) {
    Image image;
    to_dense(sparse, image);
    return image;
}

void validate(const SparseImage& image, const char* where) {
    const std::string w = where;
    const PixelViewport& v = image.viewport;
    if (v.w < 0 || v.h < 0) {
        throw std::invalid_argument(w + ": negative size in viewport " + detail::describe(v));
    }
    const PixelViewport& r = image.roi;
    if (!r.empty() && (r.x < 0 || r.y < 0 || r.x + r.w > v.w || r.y + r.h > v.h)) {
        throw std::invalid_argument(w + ": region of interest " + detail::describe(r) +
                                    " leaves the image of size " + std::to_string(v.w) + "x" +
                                    std::to_string(v.h));
    }
    if (image.runs.size() % 2 != 0) {
        throw std::invalid_argument(w + ": " + std::to_string(image.runs.size()) +
                                    " run lengths, expected (inactive, active) pairs");
    }
    std::uint64_t covered = 0;
    std::uint64_t active = 0;
    for (std::size_t i = 0; i < image.runs.size(); ++i) {
        covered += image.runs[i];
        if (i % 2 == 1) active += image.runs[i];
    }
    const std::uint64_t area = r.empty() ? 0 : static_cast<std::uint64_t>(r.area());
    if (covered != area) {
        throw std::invalid_argument(w + ": runs cover " + std::to_string(covered) +
                                    " pixels, expected the " + std::to_string(area) +
                                    " of the region of interest " + detail::describe(r));
    }
    const std::uint64_t color_bytes = active * bytes_per_pixel(image.color_format);
    if (image.color.size() != color_bytes) {
        throw std::invalid_argument(w + ": color of " + std::to_string(image.color.size()) +
                                    " bytes, expected " + std::to_string(color_bytes) + " for " +
                                    std::to_string(active) + " active " +
                                    to_string(image.color_format) + " pixels");
    }
    const std::uint64_t depth_values = image.depth ? active : 0;
    if (image.depth_values.size() != depth_values) {
        throw std::invalid_argument(w + ": " + std::to_string(image.depth_values.size()) +
                                    " depth values, expected " + std::to_string(depth_values));
    }
}

}  // namespace tessera::composite
