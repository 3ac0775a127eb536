// libFuzzer entry point for the raw decoder.
#include "fuzz_decode.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tessera::composite;
    static const auto codec = make_codec(parse_codec_spec("raw"));
    return tessera::fuzz::decode_one(*codec, PlaneFormat::rgba8, data, size);
}
