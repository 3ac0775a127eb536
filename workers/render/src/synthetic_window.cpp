// The synthetic backend's window: a CPU framebuffer (premultiplied RGBA8 and
// float depth, rows bottom-up as in GL, and a copy of the color in the
// window's planes where they are float) that a draw fills with a pattern, so
// that the pipeline around it (readback, codecs, transfer, compositing) can
// be measured and tested without GL, as the paper's trivial geometry meant.
//
// The pattern is a pure function of a pixel's destination coordinates, the
// view matrix and the data range, never of the window or channel that draws
// it: the destination is cut into 8x8 cells, each cell hashes to a color and
// a "data" value in [0, 1), and a draw of range [a, b) fills only the cells
// whose data lies in [a, b). Tiles of a 2D split therefore assemble into the
// single channel's image bit for bit, and so do the ranges of a DB split
// under the depth test, since every pixel belongs to exactly one range.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tessera/composite/roi.hpp"
#include "window_impl.hpp"

namespace tessera::render {
namespace {

using core::PixelViewport;
using core::PlanTask;

// Pixels are packed as one 32-bit word, R in the lowest byte, so that a row
// is filled with word stores and copied out as RGBA bytes.
static_assert(std::endian::native == std::endian::little,
              "the synthetic framebuffer packs RGBA8 little-endian");

constexpr int cell_shift = 3;  // 8x8 pixel cells
constexpr std::uint32_t cell_mask = (1u << cell_shift) - 1;
constexpr double data_scale = 0x1p24;

std::uint32_t pack(const std::array<float, 4>& color) {
    std::uint32_t word = 0;
    for (int c = 0; c < 4; ++c) {
        const float v = std::clamp(color[std::size_t(c)], 0.f, 1.f) * 255.f + .5f;
        word |= std::uint32_t(v) << (8 * c);
    }
    return word;
}

// What the pattern of a draw depends on; a draw with the same key is the
// same picture.
struct DrawKey {
    PixelViewport pixel_viewport;
    PixelViewport destination_viewport;
    core::Matrix4 view_matrix;
    core::Range range;
    friend bool operator==(const DrawKey&, const DrawKey&) = default;
};

// Where the camera moves the pattern: a shift in pixels from the view
// matrix's translation and from the rotation entries an orbit (8, 9) or a
// roll (1, 4) changes, so that any camera motion of the presets moves the
// picture and the two eyes of a stereo pair differ.
struct Shift {
    std::uint32_t x = 0, y = 0;
};

std::uint32_t wrap(double pixels) {
    // Shifts repeat every 2^24 pixels; only absurd matrices get there.
    return std::uint32_t(std::int64_t(std::llround(std::fmod(pixels, data_scale))));
}

Shift camera_shift(const core::Matrix4& v) {
    for (std::size_t i = 0; i < v.size(); ++i) {
        if (!std::isfinite(v[i])) {
            throw std::invalid_argument("synthetic window: view matrix entry " + std::to_string(i) +
                                        " is " + std::to_string(v[i]) +
                                        ", expected a finite number");
        }
    }
    return {wrap(256 * (v[12] + .5 * v[14]) + 128 * (v[8] + v[4])),
            wrap(256 * (v[13] + .25 * v[14]) + 128 * (v[9] - v[1]))};
}

// A range bound as an integer data value: data d is in [a, b) exactly when
// bound(a) <= d < bound(b), with the same rounding on both sides of a seam.
std::uint32_t data_bound(double r, const core::Range& range) {
    if (!(r >= 0 && r <= 1)) {
        throw std::invalid_argument("synthetic window: range [" + std::to_string(range.start) +
                                    " " + std::to_string(range.end) +
                                    "], expected bounds within [0, 1]");
    }
    return std::uint32_t(std::ceil(r * data_scale));
}

struct Pattern {
    Shift shift;
    std::uint32_t first = 0;  // data bound of the range's start
    std::uint32_t span = 0;   // data values in the range
    // Dense coverage: every cell, at a depth and color that its range mixes in.
    bool every_cell = false;
};

// A cell's pixel and depth: integer hashing only, no transcendentals.
struct Cell {
    std::uint32_t pixel;
    float depth;
    bool drawn;
};

template <bool opaque>
Cell cell(std::uint32_t column, std::uint32_t row_hash, std::uint32_t ramp, const Pattern& p) {
    std::uint32_t h = column * 0x9E3779B1u ^ row_hash;
    if (p.every_cell) h ^= p.first * 0x27D4EB2Fu;
    h ^= h >> 15;
    h *= 0x2C1B3C6Du;
    h ^= h >> 12;
    const std::uint32_t data = h >> 8;
    const std::uint32_t rgb = (h & 0xFFFFFFu) ^ ramp;
    std::uint32_t pixel;
    if constexpr (opaque) {
        pixel = rgb | 0xFF000000u;
    } else {
        // Alpha in [96, 223], color premultiplied with exact rounding of
        // c * a / 255: translucent enough that "over" matters.
        const std::uint32_t a = 96 + (h >> 25);
        const std::uint32_t r = (rgb & 0xFFu) * a + 128;
        const std::uint32_t g = ((rgb >> 8) & 0xFFu) * a + 128;
        const std::uint32_t b = ((rgb >> 16) & 0xFFu) * a + 128;
        pixel = ((r + (r >> 8)) >> 8) | (((g + (g >> 8)) >> 8) << 8) |
                (((b + (b >> 8)) >> 8) << 16) | (a << 24);
    }
    // data < 2^24 is exact in a float; depth lies in [0.25, 0.75], in front
    // of the cleared far plane.
    const float z = static_cast<float>(data) * 0x1p-25f + .25f;
    return {pixel, z, p.every_cell || data - p.first < p.span};
}

// One row of a draw: `u` is the first pixel's destination x, `v` the row's
// destination y, both shifted by the camera. A cell's row is one value, so
// the row is filled run by run, each cell hashed once.
template <bool clearing, bool opaque>
void fill_row(std::uint32_t* color, float* depth, int w, std::uint32_t u, std::uint32_t v,
              const Pattern& p, std::uint32_t clear_color, float clear_depth) {
    const std::uint32_t row_hash = (v >> cell_shift) * 0x85EBCA77u;
    // A ramp down each cell's rows on every channel, so that a cell is not
    // one flat color (codecs see runs of 8, not of 64).
    const std::uint32_t ramp = ((v & cell_mask) << 4) * 0x010101u;
    for (int i = 0; i < w;) {
        const std::uint32_t x = u + std::uint32_t(i);
        const int run = std::min(int(cell_mask + 1 - (x & cell_mask)), w - i);
        const Cell c = cell<opaque>(x >> cell_shift, row_hash, ramp, p);
        if constexpr (clearing) {
            // Every run is written, the value chosen without a branch:
            // ranges draw cells at random, which a branch predicts badly.
            std::fill_n(color + i, run, c.drawn ? c.pixel : clear_color);
            std::fill_n(depth + i, run, c.drawn ? c.depth : clear_depth);
        } else if (c.drawn) {
            std::fill_n(color + i, run, c.pixel);
            std::fill_n(depth + i, run, c.depth);
        }
        i += run;
    }
}

class SyntheticWindow final : public Window::Impl {
public:
    SyntheticWindow(PixelViewport window_size, const Scene& scene, core::ColorFormat color_planes)
        : Impl({0, 0, window_size.w, window_size.h}, scene_clear_value(scene), color_planes),
          opaque(scene.opaque()),
          coverage(scene.synthetic_coverage),
          clear_color(pack(clear_value.color)),
          color(std::size_t(window_size.w) * std::size_t(window_size.h), clear_color),
          depth(color.size(), clear_value.depth) {}

    void clear(const PlanTask& task) override {
        clear_pending = true;
        clear_viewport = task.pixel_viewport;
        assembled_stale = true;
    }

    void draw(const PlanTask& task, TaskStatistics& stats) override {
        assembled_stale = true;
        const DrawKey key{task.pixel_viewport, task.destination_viewport, task.view_matrix,
                          task.range};
        if (last_draw && *last_draw == key) {
            // The framebuffer holds this very picture once the assembled
            // frames are taken out again.
            stats.unchanged = true;
            clear_pending = false;
            settle();
            return;
        }
        Pattern pattern;
        pattern.shift = camera_shift(task.view_matrix);
        pattern.first = data_bound(task.range.start, task.range);
        const std::uint32_t end = data_bound(task.range.end, task.range);
        pattern.span = end > pattern.first ? end - pattern.first : 0;

        // A clear of exactly the drawn viewport (what plans have) is done
        // in the same pass; any other is done first.
        pattern.every_cell = coverage != SyntheticCoverage::ranges;

        const PixelViewport& pv = task.pixel_viewport;
        const bool fused = clear_pending && clear_viewport == pv;
        if (fused) {
            restore_drawn();
        } else {
            settle();
        }
        const auto fill = fused ? (opaque ? &fill_row<true, true> : &fill_row<true, false>)
                                : (opaque ? &fill_row<false, true> : &fill_row<false, false>);
        const std::uint32_t u = std::uint32_t(task.destination_viewport.x) + pattern.shift.x;
        // A clear of pv that comes with the draw leaves what pv holds the
        // draw's alone.
        if (fused && covers(pv, touched)) touched = {};
        for (int row = 0; row < pv.h; ++row) {
            const std::size_t at = index(pv.x, pv.y + row);
            const std::uint32_t v =
                std::uint32_t(task.destination_viewport.y + row) + pattern.shift.y;
            const auto [from, to] = covered(pv, pv.y + row);
            if (fused) {
                std::fill_n(&color[at], from, clear_color);
                std::fill_n(&depth[at], from, clear_value.depth);
                std::fill_n(&color[at + std::size_t(to)], pv.w - to, clear_color);
                std::fill_n(&depth[at + std::size_t(to)], pv.w - to, clear_value.depth);
            }
            const std::size_t start = at + std::size_t(from);
            fill(&color[start], &depth[start], to - from, u + std::uint32_t(from), v, pattern,
                 clear_color, clear_value.depth);
            if (to > from)
                touched = composite::unite(touched, {pv.x + from, pv.y + row, to - from, 1});
        }
        stale = composite::unite(stale, pv);
        clear_pending = false;
        last_draw = key;
    }

    void readback(const PlanTask& task, TaskStatistics& stats, composite::Image& into) override {
        stats.color = into.has_color();
        stats.alpha = into.has_color() && !opaque;
        stats.depth = into.has_depth();
        read(task.pixel_viewport, into, &stats);
    }

    void capture(PixelViewport pixel_viewport, composite::Image& into) override {
        read(pixel_viewport, into);
    }

    // Assembled frames lie over the drawn pixels instead of overwriting
    // them: reads take each pixel from the last one that covers it, and a
    // next draw that is unchanged has its picture back by dropping them.
    void replace(PixelViewport pv, const composite::Image& image) override {
        replace_shared(pv, std::make_shared<const composite::Image>(image));
    }

    // The image itself is kept, not copied, where it is in the format of
    // the window's planes or 8-bit (which float planes hold exactly, and
    // reads convert where they ask for float); otherwise it is kept
    // converted to the planes, as a GL window's planes would hold it.
    void replace_shared(PixelViewport pv, std::shared_ptr<const composite::Image> image) override {
        settle();
        if (image->has_color() && image->color_format != planes &&
            image->color_format != composite::ColorFormat::rgba8) {
            image =
                std::make_shared<const composite::Image>(composite::convert_color(*image, planes));
        }
        overlays.push_back({pv, std::move(image)});
    }

    void show(const composite::Image& image) override {
        // There is no screen; what is shown is what the window holds.
        settle();
        overlays.clear();
        std::memcpy(color.data(), image.color.data(), image.color.size());
        touched = size;
        stale = size;
        last_draw.reset();
    }

    Backend backend() const override { return Backend::synthetic; }

private:
    // An assembled frame over the drawn pixels of `viewport`.
    struct Overlay {
        PixelViewport viewport;
        std::shared_ptr<const composite::Image> image;  // rows of viewport.w pixels
    };

    // One plane of the drawn pixels or of an overlay: its place in the
    // window, its pixels of `units` values of T, and for color their format.
    template <typename T>
    struct Layer {
        PixelViewport viewport;
        const T* pixels;
        std::size_t units = 1;
        composite::ColorFormat format = composite::ColorFormat::none;
    };

    // The columns of row `y` a draw of `pv` covers, relative to pv.x: all
    // of them, or sparse coverage's disk (centered in the window, a quarter
    // of its area).
    std::pair<int, int> covered(const PixelViewport& pv, int y) const {
        if (coverage != SyntheticCoverage::sparse) return {0, pv.w};
        const double radius = std::sqrt(.25 * size.w * size.h / std::numbers::pi);
        const double dy = y + .5 - .5 * size.h;
        if (std::abs(dy) >= radius) return {0, 0};
        const double half = std::sqrt(radius * radius - dy * dy);
        const int from = std::clamp(int(std::lround(.5 * size.w - half)) - pv.x, 0, pv.w);
        const int to = std::clamp(int(std::lround(.5 * size.w + half)) - pv.x, from, pv.w);
        return {from, to};
    }

    std::size_t index(int x, int y) const {
        return std::size_t(y) * std::size_t(size.w) + std::size_t(x);
    }

    // Copies the rows of `pv` of one plane into `out`, rows `out_stride`
    // pixels apart, as reads see them: from the last layer that covers a
    // row's whole span, else the drawn pixels, with the layers that cover
    // part of it after that one on top. copy(to, from, pixels, layer)
    // moves a run of a layer's pixels into `out`, whose pixels are
    // `out_units` values of T, copying or converting them.
    template <typename T, typename Copy>
    void copy_rows(T* out, std::size_t out_stride, std::size_t out_units, const Layer<T>& drawn,
                   PixelViewport pv, const std::vector<Layer<T>>& layers, Copy&& copy) const {
        for (int y = pv.y; y < pv.y + pv.h; ++y) {
            auto on_row = [&](const Layer<T>& l) {
                return y >= l.viewport.y && y < l.viewport.y + l.viewport.h;
            };
            auto at = [&](const Layer<T>& l, int x) {
                return l.pixels + (std::size_t(y - l.viewport.y) * std::size_t(l.viewport.w) +
                                   std::size_t(x - l.viewport.x)) *
                                      l.units;
            };
            std::size_t base = layers.size();
            for (std::size_t k = layers.size(); k-- > 0;) {
                const auto& v = layers[k].viewport;
                if (on_row(layers[k]) && v.x <= pv.x && v.x + v.w >= pv.x + pv.w) {
                    base = k;
                    break;
                }
            }
            const Layer<T>& from = base < layers.size() ? layers[base] : drawn;
            T* row = out + std::size_t(y - pv.y) * out_stride * out_units;
            copy(row, at(from, pv.x), std::size_t(pv.w), from);
            for (std::size_t k = base < layers.size() ? base + 1 : 0; k < layers.size(); ++k) {
                if (!on_row(layers[k])) continue;
                const int x0 = std::max(pv.x, layers[k].viewport.x);
                const int x1 = std::min(pv.x + pv.w, layers[k].viewport.x + layers[k].viewport.w);
                if (x1 <= x0) continue;
                copy(row + std::size_t(x0 - pv.x) * out_units, at(layers[k], x0),
                     std::size_t(x1 - x0), layers[k]);
            }
        }
    }

    // Where an assembled frame may hold other than the window's clear
    // value: outside its region of interest it holds its own clear value,
    // which is the window's where the frame came from a window of this
    // scene (its depth too where it carries depth), as the drawn pixels
    // outside `touched` do. A composited tile of a sparse picture is read
    // where its picture lies, not over its whole viewport.
    PixelViewport held(const Overlay& o) const {
        const composite::Image& image = *o.image;
        const bool clear_alike = image.clear.color == clear_value.color &&
                                 (!image.has_depth() || image.clear.depth == clear_value.depth);
        if (!clear_alike) return o.viewport;
        if (image.roi.empty()) return {};
        return {o.viewport.x + image.roi.x, o.viewport.y + image.roi.y, image.roi.w, image.roi.h};
    }

    // The drawn pixels come back: the assembled frames over them go.
    void restore_drawn() {
        overlays.clear();
        assembled_stale = false;
    }

    // What a clear or draw left to do before the pixels are used: the
    // assembled frames they discard go, and a clear no draw followed is
    // done. Depth is cleared with color whatever the task names, as one
    // glClear of a GL window does: a later readback of depth must not see
    // the last frame's.
    void settle() {
        if (assembled_stale) restore_drawn();
        if (!clear_pending) return;
        const PixelViewport& pv = clear_viewport;
        for (int row = 0; row < pv.h; ++row) {
            const std::size_t at = index(pv.x, pv.y + row);
            std::fill_n(&color[at], pv.w, clear_color);
            std::fill_n(&depth[at], pv.w, clear_value.depth);
        }
        if (covers(pv, touched)) touched = {};
        stale = composite::unite(stale, pv);
        clear_pending = false;
        last_draw.reset();
    }

    // The drawn pixels in the format of the window's planes: the 8-bit
    // pixels themselves, or their float copy brought up to date where draws
    // and clears changed them since, so a draw that stays the same picture
    // is converted once, not on every read.
    const std::uint8_t* drawn_planes() {
        const auto* pixels = reinterpret_cast<const std::uint8_t*>(color.data());
        if (planes == composite::ColorFormat::rgba8) return pixels;
        const std::size_t bpp = composite::bytes_per_pixel(planes);
        if (wide.empty()) {
            wide.resize(color.size() * bpp);
            stale = size;
        }
        for (int y = stale.y; y < stale.y + stale.h; ++y) {
            const std::size_t at = index(stale.x, y);
            composite::convert_pixels(pixels + at * 4, composite::ColorFormat::rgba8,
                                      wide.data() + at * bpp, planes, std::size_t(stale.w));
        }
        stale = {};
        return wide.data();
    }

    // Copies the pixels of `pv` that draws and assembled frames may have
    // touched into the image's buffers, each row once (readback is what
    // this backend measures), and writes the clear value into the others.
    void read(PixelViewport pv, composite::Image& image, TaskStatistics* stats = nullptr) {
        // Where the buffers may hold pixels other than the clear value.
        const PixelViewport dirty = image.roi;
        settle();
        PixelViewport region = touched;
        for (const auto& o : overlays) region = composite::unite(region, held(o));
        region = composite::intersect(region, pv);
        const PixelViewport in_image{region.x - pv.x, region.y - pv.y, region.w, region.h};
        const std::size_t first =
            std::size_t(in_image.y) * std::size_t(pv.w) + std::size_t(in_image.x);
        if (image.has_color() && !region.empty()) {
            // Every layer as it is held, converted in the copy where its
            // format is not the read's. 8-bit reads take the drawn 8-bit
            // pixels, which float planes hold exactly.
            auto layer = [](PixelViewport viewport, const std::uint8_t* pixels,
                            composite::ColorFormat format) {
                return Layer<std::uint8_t>{viewport, pixels, composite::bytes_per_pixel(format),
                                           format};
            };
            std::vector<Layer<std::uint8_t>> layers;
            for (const auto& o : overlays) {
                layers.push_back(layer(o.viewport, o.image->color.data(), o.image->color_format));
            }
            const bool eight = image.color_format == composite::ColorFormat::rgba8;
            const auto drawn =
                eight ? layer(size, reinterpret_cast<const std::uint8_t*>(color.data()),
                              composite::ColorFormat::rgba8)
                      : layer(size, drawn_planes(), planes);
            const std::size_t bpp = composite::bytes_per_pixel(image.color_format);
            copy_rows(image.color.data() + first * bpp, std::size_t(pv.w), bpp, drawn, region,
                      layers,
                      [&](std::uint8_t* to, const std::uint8_t* from, std::size_t pixels,
                          const Layer<std::uint8_t>& l) {
                          composite::convert_pixels(from, l.format, to, image.color_format, pixels);
                      });
        }
        if (image.has_depth() && !region.empty()) {
            std::vector<Layer<float>> layers;
            for (const auto& o : overlays) {
                if (o.image->has_depth()) layers.push_back({o.viewport, o.image->depth.data()});
            }
            copy_rows(image.depth.data() + first, std::size_t(pv.w), 1, {size, depth.data()},
                      region, layers,
                      [](float* to, const float* from, std::size_t pixels, const Layer<float>&) {
                          std::memcpy(to, from, pixels * sizeof(float));
                      });
        }
        composite::update_roi(image, in_image);
        composite::clear_outside_roi(image, dirty);
        if (stats) stats->pixels_read = std::size_t(region.area());
    }

    const bool opaque;
    const SyntheticCoverage coverage;
    const std::uint32_t clear_color;
    std::vector<std::uint32_t> color;
    std::vector<float> depth;
    // Float planes: `color` in their format, up to date outside `stale`.
    std::vector<std::uint8_t> wide;
    PixelViewport stale;

    bool clear_pending = false;
    PixelViewport clear_viewport;
    // Every drawn pixel that may differ from the clear value lies in here;
    // the assembled frames over them are apart.
    PixelViewport touched;
    // Assembled frames over the drawn pixels, in the order they came.
    std::vector<Overlay> overlays;
    // A clear or draw came after the last replace: the assembled frames go
    // before the pixels are next used.
    bool assembled_stale = false;
    std::optional<DrawKey> last_draw;
};

}  // namespace

std::unique_ptr<Window::Impl> make_synthetic_window(PixelViewport size, const Scene& scene,
                                                    core::ColorFormat planes) {
    if (size.w <= 0 || size.h <= 0) {
        throw std::invalid_argument("synthetic window: size " + std::to_string(size.w) + "x" +
                                    std::to_string(size.h) + " must be positive");
    }
    return std::make_unique<SyntheticWindow>(size, scene, planes);
}

}  // namespace tessera::render
