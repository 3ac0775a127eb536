// Rows are copied with memcpy and cleared with memset or fill_n, which
// glibc and libstdc++ vectorize for the machine they run on.
#include "tessera/composite/tile_assembly.hpp"

#include <cstring>
#include <stdexcept>
#include <string>

#include "pixel_rows.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/composite/row_parallel.hpp"

namespace tessera::composite {

namespace {

void require_same_layout(const Image& a, const Image& b, const char* where) {
    if (a.color_format != b.color_format || a.has_depth() != b.has_depth()) {
        throw std::invalid_argument(std::string(where) + ": tile has " + to_string(a.color_format) +
                                    (a.has_depth() ? " + depth" : "") + ", destination has " +
                                    to_string(b.color_format) + (b.has_depth() ? " + depth" : ""));
    }
    if (a.premultiplied != b.premultiplied) {
        throw std::invalid_argument(std::string(where) +
                                    ": tile and destination differ in premultiplied alpha");
    }
    if (!(a.clear == b.clear)) {
        throw std::invalid_argument(std::string(where) +
                                    ": tile and destination have different clear values");
    }
}

// Copies `source` into `target` over `area` (channel coordinates, inside
// both): the part inside `copied` from the source, the rest cleared.
void copy_area(const Image& source, Image& target, const PixelViewport& area,
               const PixelViewport& copied, int threads) {
    const std::size_t bpp = bytes_per_pixel(source.color_format);
    for_row_bands(area.h, threads, [&](int band_begin, int band_end) {
        for (int y = area.y + band_begin; y < area.y + band_end; ++y) {
            const bool row_copied = !copied.empty() && y >= copied.y && y < copied.y + copied.h;
            if (!row_copied) {
                detail::fill_clear(target, y, area.x, area.x + area.w);
                continue;
            }
            detail::fill_clear(target, y, area.x, copied.x);
            const auto count = static_cast<std::size_t>(copied.w);
            if (bpp != 0) {
                std::memcpy(detail::color_at(target, copied.x, y),
                            detail::color_at(source, copied.x, y), count * bpp);
            }
            if (source.has_depth()) {
                std::memcpy(detail::depth_at(target, copied.x, y),
                            detail::depth_at(source, copied.x, y), count * sizeof(float));
            }
            detail::fill_clear(target, y, copied.x + copied.w, area.x + area.w);
        }
    });
}

}  // namespace

void assemble_tile(const Image& tile, Image& destination, int threads) {
    validate(tile, "assemble_tile: tile");
    validate(destination, "assemble_tile: destination");
    // A tile without pixels has no buffers to compare, and places nothing.
    if (tile.viewport.empty()) return;
    require_same_layout(tile, destination, "assemble_tile");
    const PixelViewport area = intersect(tile.viewport, destination.viewport);
    if (area.empty()) return;
    const PixelViewport copied = intersect(detail::roi_in_channel(tile), area);
    copy_area(tile, destination, area, copied, threads);
    const PixelViewport placed = detail::roi_in_image(copied, destination);
    // Clearing the overlap may have emptied part of the old region of
    // interest; it stays a bounding box, if a loose one, until detected.
    destination.roi = unite(destination.roi, placed);
}

Image extract_tile(const Image& image, const PixelViewport& region, int threads) {
    validate(image, "extract_tile");
    const PixelViewport area = intersect(region, image.viewport);
    Image tile;
    tile.viewport = area.empty() ? PixelViewport{region.x, region.y, 0, 0} : area;
    tile.color_format = image.color_format;
    tile.premultiplied = image.premultiplied;
    tile.clear = image.clear;
    const auto pixels = static_cast<std::size_t>(area.area());
    const PixelViewport copied = intersect(detail::roi_in_channel(image), area);
    tile.roi = detail::roi_in_image(copied, tile);
    // Full-width rows inside the region of interest are one contiguous
    // run: copy them in one go, without first zeroing the new buffers.
    if (!area.empty() && copied == area && area.x == image.viewport.x &&
        area.w == image.viewport.w) {
        const std::uint8_t* color = detail::color_at(image, area.x, area.y);
        tile.color.assign(color, color + pixels * bytes_per_pixel(image.color_format));
        if (image.has_depth()) {
            const float* depth = detail::depth_at(image, area.x, area.y);
            tile.depth.assign(depth, depth + pixels);
        }
        return tile;
    }
    tile.color.resize(pixels * bytes_per_pixel(image.color_format));
    if (image.has_depth()) tile.depth.resize(pixels);
    if (area.empty()) return tile;
    copy_area(image, tile, area, copied, threads);
    return tile;
}

void place_color(const Image& tile, Image& into) {
    const auto region = intersect(tile.viewport, into.viewport);
    const std::size_t from_bpp = bytes_per_pixel(tile.color_format);
    const std::size_t to_bpp = bytes_per_pixel(into.color_format);
    for (int y = region.y; y < region.y + region.h; ++y) {
        const std::size_t from = std::size_t(y - tile.viewport.y) * std::size_t(tile.viewport.w) +
                                 std::size_t(region.x - tile.viewport.x);
        const std::size_t to = std::size_t(y - into.viewport.y) * std::size_t(into.viewport.w) +
                               std::size_t(region.x - into.viewport.x);
        convert_pixels(&tile.color[from * from_bpp], tile.color_format, &into.color[to * to_bpp],
                       into.color_format, std::size_t(region.w));
    }
    into.roi = unite(into.roi,
                     {region.x - into.viewport.x, region.y - into.viewport.y, region.w, region.h});
}

}  // namespace tessera::composite
