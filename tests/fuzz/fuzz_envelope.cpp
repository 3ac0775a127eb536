// libFuzzer entry point for what the ZeroMQ planes take from a peer: the
// input is a multipart message (parts of 2-byte little-endian length and
// their bytes, the rest the last part), sent over inproc and received as a
// render client's inbox and the server's report inbox receive, then taken
// apart as they do (a plan, a frame part decoded into a small window); and
// its first part decoded as the control endpoint decodes an AgentMessage.
// A TransportError or another std::exception with a message is the
// expected answer to bad input; a crash or an abort is a finding.
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "tessera/core/frame_plan_proto.hpp"
#include "tessera/server/protocol.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/message.hpp"
#include "tessera/v1/session.pb.h"

namespace {

std::vector<std::string> parts_of(const std::uint8_t* data, std::size_t size) {
    std::vector<std::string> parts;
    std::size_t at = 0;
    while (at + 2 <= size && parts.size() < 8) {
        const std::size_t length = std::size_t{data[at]} | std::size_t{data[at + 1]} << 8;
        at += 2;
        if (length > size - at) break;
        parts.emplace_back(reinterpret_cast<const char*>(data + at), length);
        at += length;
    }
    if (at < size || parts.empty()) {
        parts.emplace_back(reinterpret_cast<const char*>(data + at), size - at);
    }
    return parts;
}

// One inproc pair for the whole run: what one input sends, the next
// receive takes whole.
struct Pair {
    zmq::context_t context{1};
    zmq::socket_t in{context, zmq::socket_type::pair};
    zmq::socket_t out{context, zmq::socket_type::pair};
    Pair() {
        in.bind("inproc://fuzz-envelope");
        out.connect("inproc://fuzz-envelope");
    }
};

void take_apart(tessera::transport::AnyMessage message) {
    namespace v1 = tessera::v1;
    if (message.is<v1::FrameTasks>()) {
        const auto tasks = tessera::transport::unpack<v1::FrameTasks>(std::move(message));
        (void)tessera::core::from_proto(tasks.header.plan());
    } else if (message.is<v1::FramePart>()) {
        const auto part = std::make_shared<const tessera::transport::FrameMessage>(
            tessera::transport::unpack<v1::FramePart>(std::move(message)));
        tessera::transport::FrameExpectations expected;
        expected.destination = {0, 0, 64, 64};
        expected.color_formats = {tessera::composite::ColorFormat::rgba8,
                                  tessera::composite::ColorFormat::none};
        expected.depth = part->header.depth();
        if (tessera::transport::carries_active_pixels(*part)) {
            // As a render client takes a sparse depth frame: lent, not expanded.
            (void)tessera::transport::decode_sparse_frame(part, expected);
        }
        (void)tessera::transport::decode_frame(*part, expected);
    } else if (message.is<v1::SessionPeers>()) {
        (void)tessera::transport::unpack<v1::SessionPeers>(std::move(message));
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static Pair pair;
    const auto parts = parts_of(data, size);
    (void)tessera::server::decode(parts.front(), 4u << 20);
    for (std::size_t i = 0; i < parts.size(); ++i) {
        pair.out.send(zmq::buffer(parts[i]),
                      i + 1 < parts.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
    tessera::transport::ReceiveLimits limits;
    limits.max_payloads = 4;
    limits.max_payload_bytes = 1u << 20;
    try {
        take_apart(tessera::transport::receive_any(pair.in, limits));
    } catch (const std::exception&) {
        // Refused, as bad input must be: a message says why.
    }
    return 0;
}
