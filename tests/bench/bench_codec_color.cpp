// Codecs on a rendered-looking rgba8 frame at 1280x1024: encode and decode
// throughput (bytes_per_second counts the raw plane's bytes), compressed
// size ratio, and error (PSNR over RGB in dB, largest absolute error in
// 8-bit levels), so each setting's cost and accuracy sit side by side.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "../unit/composite/codec_frames.hpp"

namespace {

using namespace tessera::composite;

constexpr std::uint32_t width = 1280, height = 1024;
const char* const specs[] = {"raw",    "rle",     "lz4",     "zstd:1",  "zstd:3",
                             "zstd:9", "jpeg:50", "jpeg:75", "jpeg:90", "jpeg:95"};

const std::vector<std::uint8_t>& frame() {
    static const std::vector<std::uint8_t> pixels = frames::rendered_color(width, height);
    return pixels;
}

void report(benchmark::State& state, const Codec& codec, const std::vector<std::uint8_t>& encoded) {
    const PlaneShape shape{PlaneFormat::rgba8, width, height};
    const auto decoded = codec.decode(encoded, shape);
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * frame().size()));
    state.counters["ratio"] =
        static_cast<double>(frame().size()) / static_cast<double>(encoded.size());
    state.counters["psnr_db"] = frames::psnr_rgb(frame(), decoded);
    state.counters["max_abs_error"] = frames::max_abs_error(frame(), decoded);
}

void encode(benchmark::State& state, const char* spec) {
    const auto codec = make_codec(parse_codec_spec(spec));
    const PlaneView plane{{PlaneFormat::rgba8, width, height}, frame()};
    std::vector<std::uint8_t> encoded;
    for (auto _ : state) {
        encoded = codec->encode(plane);
        benchmark::DoNotOptimize(encoded.data());
    }
    report(state, *codec, encoded);
}

void decode(benchmark::State& state, const char* spec) {
    const auto codec = make_codec(parse_codec_spec(spec));
    const PlaneShape shape{PlaneFormat::rgba8, width, height};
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
        benchmark::RegisterBenchmark(("codec_encode/rgba8_1280x1024/" + std::string(spec)).c_str(),
                                     encode, spec)
            ->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(("codec_decode/rgba8_1280x1024/" + std::string(spec)).c_str(),
                                     decode, spec)
            ->Unit(benchmark::kMillisecond);
    }
    return true;
}();

}  // namespace
