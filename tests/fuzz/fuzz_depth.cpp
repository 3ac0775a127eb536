// libFuzzer entry point for the depth decoder; the bit depth and the
// lossless codec after it come from the input, as for any receiver.
#include "fuzz_decode.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tessera::composite;
    static const auto codec = make_codec(parse_codec_spec("depth16+lz4"));
    return tessera::fuzz::decode_one(*codec, PlaneFormat::depth32f, data, size);
}
