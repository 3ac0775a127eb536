#include "tessera/render/image_file.hpp"

#include <OpenImageIO/imageio.h>

#include <cstring>
#include <stdexcept>

namespace tessera::render {
namespace {

template <typename Pixels, typename T = typename Pixels::value_type>
std::vector<T> flip_rows(const Pixels& pixels, int width, int height, int channels) {
    std::vector<T> out(pixels.size());
    const std::size_t row = std::size_t(width) * std::size_t(channels);
    for (int y = 0; y < height; ++y) {
        std::memcpy(&out[std::size_t(height - 1 - y) * row], &pixels[std::size_t(y) * row],
                    row * sizeof(T));
    }
    return out;
}

template <typename T>
void write(const std::filesystem::path& file, int width, int height, int channels,
           OIIO::TypeDesc type, const std::vector<T>& top_down, const char* what) {
    auto out = OIIO::ImageOutput::create(file.string());
    if (!out) {
        throw std::runtime_error(file.string() + ": cannot write " + what + ": " +
                                 OIIO::geterror());
    }
    OIIO::ImageSpec spec(width, height, channels, type);
    if (channels == 1) spec.channelnames = {"Z"};
    if (!out->open(file.string(), spec) || !out->write_image(type, top_down.data()) ||
        !out->close()) {
        throw std::runtime_error(file.string() + ": cannot write " + what + ": " + out->geterror());
    }
}

}  // namespace

void write_color(const composite::Image& image, const std::filesystem::path& file) {
    if (image.color_format != composite::ColorFormat::rgba8) {
        throw std::invalid_argument(file.string() + ": expected an rgba8 image, got " +
                                    composite::to_string(image.color_format));
    }
    write(file, image.viewport.w, image.viewport.h, 4, OIIO::TypeDesc::UINT8,
          flip_rows(image.color, image.viewport.w, image.viewport.h, 4), "color");
}

void write_depth(const composite::Image& image, const std::filesystem::path& file) {
    if (!image.has_depth()) {
        throw std::invalid_argument(file.string() +
                                    ": the image has no depth (the plan reads back color only)");
    }
    write(file, image.viewport.w, image.viewport.h, 1, OIIO::TypeDesc::FLOAT,
          flip_rows(image.depth, image.viewport.w, image.viewport.h, 1), "depth");
}

composite::Image read_color(const std::filesystem::path& file) {
    auto in = OIIO::ImageInput::open(file.string());
    if (!in) throw std::runtime_error(file.string() + ": cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<std::uint8_t> top_down(std::size_t(spec.width) * std::size_t(spec.height) * 4, 255);
    const int channels = std::min(spec.nchannels, 4);
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, top_down.data(), 4)) {
        throw std::runtime_error(file.string() + ": cannot read: " + in->geterror());
    }
    composite::Image image = composite::make_image({0, 0, spec.width, spec.height},
                                                   composite::ColorFormat::rgba8, false);
    image.color = flip_rows(top_down, spec.width, spec.height, 4);
    return image;
}

}  // namespace tessera::render
