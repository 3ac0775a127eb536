// Writes the seed corpus: small valid encodings for each decoder, from the
// deterministic planes of the unit tests, and the messages of the ZeroMQ
// planes as their parts travel (fuzz_envelope.cpp's input format). Run by
// hand after a format change:
//
//   tessera-fuzz-corpus tests/fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "../unit/composite/codec_frames.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/v1/session.pb.h"

namespace {

using namespace tessera::composite;

struct Seed {
    std::string decoder;
    std::string spec;
    std::string name;
    PlaneShape shape;
    std::vector<std::uint8_t> pixels;
};

std::vector<Seed> seeds() {
    std::vector<Seed> out;
    const auto color = [&](const std::string& decoder, const std::string& spec) {
        out.push_back({decoder,
                       spec,
                       "rendered_rgba8_16x12",
                       {PlaneFormat::rgba8, 16, 12},
                       frames::rendered_color(16, 12)});
        out.push_back({decoder,
                       spec,
                       "random_rgba8_5x3",
                       {PlaneFormat::rgba8, 5, 3},
                       frames::random_bytes(5 * 3 * 4, 7)});
        out.push_back({decoder,
                       spec,
                       "cleared_rgba8_16x16",
                       {PlaneFormat::rgba8, 16, 16},
                       std::vector<std::uint8_t>(16 * 16 * 4)});
        out.push_back({decoder,
                       spec,
                       "rendered_rgba8_1x1",
                       {PlaneFormat::rgba8, 1, 1},
                       frames::rendered_color(1, 1)});
        out.push_back({decoder, spec, "empty_rgba8_0x4", {PlaneFormat::rgba8, 0, 4}, {}});
    };
    for (const char* decoder : {"raw", "rle", "lz4", "zstd"}) {
        const std::string spec = std::string(decoder) == "zstd" ? "zstd:3" : decoder;
        color(decoder, spec);
        out.push_back({decoder,
                       spec,
                       "random_rgba16f_4x3",
                       {PlaneFormat::rgba16f, 4, 3},
                       frames::random_bytes(4 * 3 * 8, 8)});
        out.push_back({decoder,
                       spec,
                       "rendered_depth32f_12x9",
                       {PlaneFormat::depth32f, 12, 9},
                       frames::depth_bytes(frames::rendered_depth(12, 9))});
    }
    color("jpeg", "jpeg:75");
    auto varying = frames::rendered_color(16, 12);
    for (std::size_t i = 3; i < varying.size(); i += 8) varying[i] = 0;
    out.push_back({"jpeg", "jpeg:75", "alpha_rgba8_16x12", {PlaneFormat::rgba8, 16, 12}, varying});
    for (const char* spec : {"depth16+lz4", "depth24+rle", "depth32+zstd:3", "depth16+raw"}) {
        std::string name = std::string("rendered_12x9_") + spec;
        for (char& c : name) c = (c == '+' || c == ':') ? '_' : c;
        out.push_back({"depth",
                       spec,
                       name,
                       {PlaneFormat::depth32f, 12, 9},
                       frames::depth_bytes(frames::rendered_depth(12, 9))});
    }
    return out;
}

}  // namespace

// A message's parts as fuzz_envelope.cpp reads them: each a 2-byte
// little-endian length and its bytes.
template <class Header>
std::string envelope_input(tessera::transport::Message<Header> message) {
    zmq::context_t context{1};
    zmq::socket_t in{context, zmq::socket_type::pair};
    zmq::socket_t out{context, zmq::socket_type::pair};
    in.bind("inproc://corpus");
    out.connect("inproc://corpus");
    tessera::transport::send(out, std::move(message));
    std::vector<zmq::message_t> parts;
    (void)zmq::recv_multipart(in, std::back_inserter(parts));
    std::string bytes;
    for (const auto& part : parts) {
        bytes += static_cast<char>(part.size() & 0xff);
        bytes += static_cast<char>(part.size() >> 8);
        bytes += part.to_string();
    }
    return bytes;
}

std::vector<std::pair<std::string, std::string>> envelope_seeds() {
    namespace v1 = tessera::v1;
    Image image = make_image({0, 0, 8, 6}, ColorFormat::rgba8, true);
    image.color = frames::rendered_color(8, 6);
    image.roi = image.viewport;  // every pixel drawn, as a readback has them
    for (std::size_t i = 0; i < image.depth.size(); ++i) image.depth[i] = float(i) / 48.0f;
    tessera::transport::FrameLabel label{"s1", 3, "frame.channel1", "channel2", "cyclop"};
    std::vector<std::pair<std::string, std::string>> out;
    out.emplace_back("frame_part_lz4_raw_8x6",
                     envelope_input(tessera::transport::encode_frame(
                         image, parse_codec_spec("lz4"), parse_codec_spec("raw"), label)));
    // A diagonal of drawn pixels on the clear value: its active pixels
    // travel alone, with their runs.
    Image sparse = make_image({0, 0, 8, 6}, ColorFormat::rgba8, true);
    for (int i = 0; i < 6; ++i) {
        const auto p = static_cast<std::size_t>(i * 8 + i);
        sparse.color[4 * p] = static_cast<std::uint8_t>(40 * i);
        sparse.color[4 * p + 3] = 255;
        sparse.depth[p] = float(i) / 8.0f;
    }
    tessera::composite::update_roi(sparse);
    out.emplace_back("frame_part_active_raw_8x6",
                     envelope_input(tessera::transport::encode_frame(
                         sparse, parse_codec_spec("raw"), parse_codec_spec("raw"), label,
                         tessera::transport::Layout::active)));
    image.depth.clear();
    out.emplace_back("frame_part_rle_8x6",
                     envelope_input(tessera::transport::encode_frame(
                         image, parse_codec_spec("rle"), parse_codec_spec("raw"), label)));
    v1::FrameTasks tasks;
    tasks.set_session_id("s1");
    tasks.mutable_plan()->set_frame(3);
    out.emplace_back("frame_tasks_empty",
                     envelope_input(tessera::transport::Message<v1::FrameTasks>{tasks, {}, {}}));
    v1::SessionPeers peers;
    peers.set_session_id("s1");
    (*peers.mutable_channel_inboxes())["channel1"] = "tcp://127.0.0.1:5555";
    out.emplace_back("session_peers",
                     envelope_input(tessera::transport::Message<v1::SessionPeers>{peers, {}, {}}));
    return out;
}

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s <corpus dir>\n", argv[0]);
        return 2;
    }
    const std::filesystem::path root = argv[1];
    for (const Seed& seed : seeds()) {
        const auto encoded =
            make_codec(parse_codec_spec(seed.spec))->encode({seed.shape, seed.pixels});
        std::filesystem::create_directories(root / seed.decoder);
        const auto path = root / seed.decoder / (seed.name + ".bin");
        std::ofstream out(path, std::ios::binary);
        out.write(reinterpret_cast<const char*>(encoded.data()),
                  static_cast<std::streamsize>(encoded.size()));
        if (!out.flush()) {
            std::fprintf(stderr, "%s: cannot write %s\n", argv[0], path.c_str());
            return 1;
        }
        std::printf("%s: %zu bytes\n", path.c_str(), encoded.size());
    }
    std::filesystem::create_directories(root / "envelope");
    for (const auto& [name, bytes] : envelope_seeds()) {
        const auto path = root / "envelope" / (name + ".bin");
        std::ofstream out(path, std::ios::binary);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        if (!out.flush()) {
            std::fprintf(stderr, "%s: cannot write %s\n", argv[0], path.c_str());
            return 1;
        }
        std::printf("%s: %zu bytes\n", path.c_str(), bytes.size());
    }
    return 0;
}
