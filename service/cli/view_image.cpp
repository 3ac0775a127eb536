#include "view_image.hpp"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <turbojpeg.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace tessera::cli {
namespace {

RgbaImage decode_jpeg(std::string_view bytes) {
    const std::unique_ptr<void, int (*)(tjhandle)> handle(tjInitDecompress(), tjDestroy);
    if (!handle) throw std::runtime_error(std::string("jpeg: ") + tjGetErrorStr2(nullptr));
    const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
    const auto size = static_cast<unsigned long>(bytes.size());
    int width = 0, height = 0, subsampling = 0, colorspace = 0;
    if (tjDecompressHeader3(handle.get(), data, size, &width, &height, &subsampling, &colorspace) !=
        0) {
        throw std::runtime_error(std::string("jpeg: ") + tjGetErrorStr2(handle.get()));
    }
    RgbaImage out{width, height,
                  std::vector<std::uint8_t>(std::size_t(width) * std::size_t(height) * 4)};
    if (tjDecompress2(handle.get(), data, size, out.rgba.data(), width, 0, height, TJPF_RGBA, 0) !=
        0) {
        throw std::runtime_error(std::string("jpeg: ") + tjGetErrorStr2(handle.get()));
    }
    return out;
}

RgbaImage decode_png(std::string_view bytes) {
    OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    // The name only picks the PNG reader; the bytes come from the proxy.
    auto in = OIIO::ImageInput::open("frame.png", nullptr, &proxy);
    if (!in) throw std::runtime_error("png: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    const int channels = spec.nchannels;
    if (channels != 3 && channels != 4) {
        throw std::runtime_error("png: " + std::to_string(channels) +
                                 " channels, expected RGB or RGBA");
    }
    const std::size_t pixels = std::size_t(spec.width) * std::size_t(spec.height);
    std::vector<std::uint8_t> file(pixels * std::size_t(channels));
    if (!in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT8, file.data())) {
        throw std::runtime_error("png: " + in->geterror());
    }
    RgbaImage out{spec.width, spec.height, {}};
    if (channels == 4) {
        out.rgba = std::move(file);
        return out;
    }
    out.rgba.resize(pixels * 4);
    for (std::size_t i = 0; i < pixels; ++i) {
        for (std::size_t c = 0; c < 3; ++c) out.rgba[4 * i + c] = file[3 * i + c];
        out.rgba[4 * i + 3] = 255;
    }
    return out;
}

}  // namespace

RgbaImage decode_image(ImageFormat format, std::string_view bytes) {
    return format == ImageFormat::png ? decode_png(bytes) : decode_jpeg(bytes);
}

}  // namespace tessera::cli
