// Depth codecs on a rendered-looking float32 depth plane at 1280x1024 (a
// few shaded spheres and a receding ground plane on a cleared background):
// encode and decode throughput (bytes_per_second counts the float plane's
// bytes), compressed size ratio, and the largest error in units of the
// depth range [0, 1].
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "../unit/composite/codec_frames.hpp"

namespace {

using namespace tessera::composite;

constexpr std::uint32_t width = 1280, height = 1024;
const char* const specs[] = {"depth32+raw", "depth32+rle",   "depth32+lz4",    "depth32+zstd:3",
                             "depth24+rle", "depth24+lz4",   "depth24+zstd:3", "depth16+rle",
                             "depth16+lz4", "depth16+zstd:3"};

const std::vector<float>& depth() {
    static const std::vector<float> values = frames::rendered_depth(width, height);
    return values;
}

const std::vector<std::uint8_t>& frame() {
    static const std::vector<std::uint8_t> bytes = frames::depth_bytes(depth());
    return bytes;
}

void report(benchmark::State& state, const Codec& codec, const std::vector<std::uint8_t>& encoded) {
    const PlaneShape shape{PlaneFormat::depth32f, width, height};
    const auto decoded = frames::depth_values(codec.decode(encoded, shape));
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * frame().size()));
    state.counters["ratio"] =
        static_cast<double>(frame().size()) / static_cast<double>(encoded.size());
    state.counters["depth_max_error"] = frames::max_depth_error(depth(), decoded);
}

void encode(benchmark::State& state, const char* spec) {
    const auto codec = make_codec(parse_codec_spec(spec));
    const PlaneView plane{{PlaneFormat::depth32f, width, height}, frame()};
    std::vector<std::uint8_t> encoded;
    for (auto _ : state) {
        encoded = codec->encode(plane);
        benchmark::DoNotOptimize(encoded.data());
    }
    report(state, *codec, encoded);
}

void decode(benchmark::State& state, const char* spec) {
    const auto codec = make_codec(parse_codec_spec(spec));
    const PlaneShape shape{PlaneFormat::depth32f, width, height};
    const auto encoded = codec->encode({shape, frame()});
    std::vector<std::uint8_t> out(frame().size());
    for (auto _ : state) {
        codec->decode(encoded, shape, out);
        benchmark::DoNotOptimize(out.data());
    }
    report(state, *codec, encoded);
}

const bool registered = [] {
    for (const char* spec : specs) {
        benchmark::RegisterBenchmark(
            ("codec_encode/depth32f_1280x1024/" + std::string(spec)).c_str(), encode, spec)
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(
            ("codec_decode/depth32f_1280x1024/" + std::string(spec)).c_str(), decode, spec)
            ->Unit(benchmark::kMillisecond);
    }
    return true;
}();

}  // namespace
