// One output frame from a render client to its compositing peer over TCP
// on loopback, per codec pair (color, depth): encode, send, receive and
// decode of a rendered-looking 1280x1024 rgba8 + depth frame, the way
// direct send moves tiles. bytes_per_second counts the raw color and depth
// bytes of the frame; wire_bytes is what the payloads held.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "../../unit/composite/codec_frames.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/transport/frame_transfer.hpp"

namespace {

using namespace tessera;

constexpr std::uint32_t width = 1280, height = 1024;

struct Pair {
    const char* color;
    const char* depth;
};

const Pair pairs[] = {{"raw", "raw"},
                      {"rle", "depth32+rle"},
                      {"lz4", "depth32+lz4"},
                      {"zstd:1", "depth24+zstd:1"},
                      {"jpeg:90", "depth24+lz4"},
                      {"jpeg:75", "depth16+lz4"}};

const composite::Image& frame() {
    static const composite::Image image = [] {
        composite::Image out =
            composite::make_image({0, 0, static_cast<int>(width), static_cast<int>(height)},
                                  composite::ColorFormat::rgba8, true);
        out.color = composite::frames::rendered_color(width, height);
        out.depth = composite::frames::rendered_depth(width, height);
        composite::update_roi(out);
        return out;
    }();
    return image;
}

void transfer(benchmark::State& state, Pair pair) {
    zmq::context_t context;
    zmq::socket_t in(context, zmq::socket_type::pull);
    zmq::socket_t out(context, zmq::socket_type::push);
    in.set(zmq::sockopt::linger, 0);
    out.set(zmq::sockopt::linger, 0);
    in.set(zmq::sockopt::rcvtimeo, 10000);
    in.bind("tcp://127.0.0.1:*");
    out.connect(in.get(zmq::sockopt::last_endpoint));
    const auto color = composite::parse_codec_spec(pair.color);
    const auto depth = composite::parse_codec_spec(pair.depth);
    transport::FrameExpectations expected;
    expected.destination = frame().viewport;
    expected.color_formats = {composite::ColorFormat::rgba8};
    expected.depth = true;
    const transport::ReceiveLimits limits{.max_payload_bytes = std::size_t{64} << 20};
    std::size_t wire = 0;
    for (auto _ : state) {
        transport::FrameMessage message = transport::encode_frame(frame(), color, depth);
        wire = 0;
        for (const auto& part : message.payloads) wire += part.size();
        transport::send(out, std::move(message));
        const auto received = transport::receive<tessera::v1::FramePart>(in, limits);
        const composite::Image image = transport::decode_frame(received, expected);
        benchmark::DoNotOptimize(image.color.data());
    }
    const std::size_t raw = frame().color.size() + frame().depth.size() * sizeof(float);
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw));
    state.counters["wire_bytes"] = static_cast<double>(wire);
    state.counters["ratio"] = static_cast<double>(raw) / static_cast<double>(wire);
    state.counters["frames_per_second"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

const bool registered = [] {
    for (const Pair& pair : pairs) {
        benchmark::RegisterBenchmark(
            ("frame_transfer/tcp/1280x1024/" + std::string(pair.color) + "," + pair.depth).c_str(),
            transfer, pair)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
    }
    return true;
}();

}  // namespace
