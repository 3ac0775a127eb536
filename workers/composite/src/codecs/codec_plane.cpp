#include "tessera/composite/codec_plane.hpp"

#include "codecs/codec_kinds.hpp"

namespace tessera::composite {

std::string_view to_string(PlaneFormat f) {
    switch (f) {
        case PlaneFormat::rgba8:
            return "rgba8";
        case PlaneFormat::rgba16f:
            return "rgba16f";
        case PlaneFormat::rgba32f:
            return "rgba32f";
        case PlaneFormat::depth32f:
            return "depth32f";
        case PlaneFormat::depth24:
            return "depth24";
        case PlaneFormat::depth16:
            return "depth16";
    }
    return "unknown";
}

PlaneFormat plane_format(ColorFormat f) {
    switch (f) {
        case ColorFormat::rgba8:
            return PlaneFormat::rgba8;
        case ColorFormat::rgba16f:
            return PlaneFormat::rgba16f;
        case ColorFormat::rgba32f:
            return PlaneFormat::rgba32f;
        case ColorFormat::none:
            break;
    }
    codec_fail("plane", "format",
               "color format none has no plane, expected rgba8, rgba16f or rgba32f");
}

}  // namespace tessera::composite
