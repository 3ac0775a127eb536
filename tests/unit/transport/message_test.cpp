#include "tessera/transport/message.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tessera/v1/frame_transfer.pb.h"

namespace tessera::transport {
namespace {

// Every receive in these tests has its message queued already or comes
// within milliseconds; the bound only keeps a broken build from hanging.
constexpr int receive_timeout_ms = 5000;

std::vector<std::uint8_t> bytes(std::size_t size, std::uint8_t seed) {
    std::vector<std::uint8_t> out(size);
    for (std::size_t i = 0; i < size; ++i) out[i] = static_cast<std::uint8_t>(seed + i * 7);
    return out;
}

v1::PixelRect rect(int x, int y, int w, int h) {
    v1::PixelRect r;
    r.set_x(x);
    r.set_y(y);
    r.set_w(w);
    r.set_h(h);
    return r;
}

Message<v1::PixelRect> sample(std::vector<std::size_t> sizes) {
    Message<v1::PixelRect> message{rect(1, 2, 3, 4), {}};
    std::uint8_t seed = 1;
    for (const std::size_t size : sizes)
        message.payloads.push_back(make_payload(bytes(size, seed++)));
    return message;
}

// A connected pair: `out` sends to `in`.
struct Link {
    zmq::context_t context;
    zmq::socket_t out{context, zmq::socket_type::push};
    zmq::socket_t in{context, zmq::socket_type::pull};

    explicit Link(const std::string& bind) {
        in.set(zmq::sockopt::rcvtimeo, receive_timeout_ms);
        in.set(zmq::sockopt::linger, 0);
        out.set(zmq::sockopt::linger, 0);
        in.bind(bind);
        out.connect(in.get(zmq::sockopt::last_endpoint));
    }

    // Parts exactly as given, for messages no sender of ours would build.
    void send_raw(const std::vector<std::string>& parts) {
        for (std::size_t i = 0; i < parts.size(); ++i) {
            out.send(zmq::buffer(parts[i]),
                     i + 1 < parts.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
        }
    }
};

std::string envelope(const google::protobuf::Message& header, std::vector<std::uint64_t> sizes) {
    v1::Envelope e;
    e.mutable_header()->PackFrom(header);
    for (const auto size : sizes) e.add_payload_sizes(size);
    return e.SerializeAsString();
}

template <class Header>
std::string refusal(zmq::socket_t& socket, const ReceiveLimits& limits = {}) {
    try {
        receive<Header>(socket, limits);
    } catch (const TransportError& e) {
        return e.what();
    }
    return "accepted";
}

// After a refusal the next message must come through whole.
void expect_still_usable(Link& link) {
    send(link.out, sample({10, 20}));
    const auto message = receive<v1::PixelRect>(link.in, {});
    EXPECT_EQ(message.header.w(), 3);
    ASSERT_EQ(message.payloads.size(), 2u);
    const auto second = payload_bytes(message.payloads[1]);
    EXPECT_EQ(std::vector<std::uint8_t>(second.begin(), second.end()), bytes(20, 2));
}

void expect_round_trip(Link& link) {
    send(link.out, sample({1000, 0, 3}));
    const auto message = receive<v1::PixelRect>(link.in, {.max_payloads = 3});
    EXPECT_EQ(message.header.x(), 1);
    EXPECT_EQ(message.header.h(), 4);
    ASSERT_EQ(message.payloads.size(), 3u);
    std::uint8_t seed = 1;
    for (std::size_t i = 0; i < 3; ++i) {
        const auto part = payload_bytes(message.payloads[i]);
        EXPECT_EQ(std::vector<std::uint8_t>(part.begin(), part.end()),
                  bytes(std::vector<std::size_t>{1000, 0, 3}[i], seed++));
    }
}

TEST(Message, RoundTripOverInproc) {
    Link link("inproc://message-round-trip");
    expect_round_trip(link);
}

TEST(Message, RoundTripOverTcpLoopbackOnAFreePort) {
    Link link("tcp://127.0.0.1:*");
    EXPECT_EQ(link.in.get(zmq::sockopt::last_endpoint).rfind("tcp://127.0.0.1:", 0), 0u);
    expect_round_trip(link);
}

TEST(Message, HeaderOnly) {
    Link link("inproc://message-header-only");
    send(link.out, sample({}));
    const auto message = receive<v1::PixelRect>(link.in, {});
    EXPECT_EQ(message.header.y(), 2);
    EXPECT_TRUE(message.payloads.empty());
}

TEST(Message, PayloadsTravelWithoutACopy) {
    Link link("inproc://message-zero-copy");
    auto message = sample({4096, 65536});
    const void* first = message.payloads[0].data();
    const void* second = message.payloads[1].data();
    send(link.out, std::move(message));
    const auto received = receive<v1::PixelRect>(link.in, {});
    // inproc hands the sender's buffers over as they are: the received
    // parts are the very buffers make_payload took.
    EXPECT_EQ(received.payloads[0].data(), first);
    EXPECT_EQ(received.payloads[1].data(), second);
}

TEST(Message, MakePayloadKeepsTheVectorsBuffer) {
    auto data = bytes(100, 3);
    const std::uint8_t* buffer = data.data();
    const zmq::message_t part = make_payload(std::move(data));
    EXPECT_EQ(payload_bytes(part).data(), buffer);
    EXPECT_EQ(payload_bytes(part).size(), 100u);
}

TEST(Message, GarbageHeaderIsRefused) {
    Link link("inproc://message-garbage");
    // Field 1 with wire type 7, which protobuf does not have.
    link.send_raw({std::string("\x0f\x00garbage", 9)});
    EXPECT_EQ(refusal<v1::PixelRect>(link.in),
              "receive: header part of 9 bytes does not parse as tessera.v1.Envelope (with a "
              "tessera.v1.PixelRect)");
    expect_still_usable(link);
}

TEST(Message, HeaderOfAnotherTypeIsRefused) {
    Link link("inproc://message-other-type");
    send(link.out, sample({5}));
    EXPECT_EQ(refusal<v1::FramePart>(link.in),
              "receive: header holds a tessera.v1.PixelRect, expected a tessera.v1.FramePart");
    expect_still_usable(link);
}

TEST(Message, TooManyPartsAreRefused) {
    Link link("inproc://message-too-many");
    send(link.out, sample({1, 2, 3}));
    EXPECT_EQ(refusal<v1::PixelRect>(link.in, {.max_payloads = 2}),
              "receive: message of 4 parts, expected at most 3 (a header and 2 payloads)");
    expect_still_usable(link);
}

TEST(Message, FewerPartsThanDeclaredAreRefused) {
    Link link("inproc://message-too-few");
    link.send_raw({envelope(rect(0, 0, 1, 1), {4, 4}), "abcd"});
    EXPECT_EQ(refusal<v1::PixelRect>(link.in), "receive: header declares 2 payloads, 1 came");
    expect_still_usable(link);
}

TEST(Message, OversizedPayloadIsRefused) {
    Link link("inproc://message-oversized");
    send(link.out, sample({64, 101}));
    EXPECT_EQ(refusal<v1::PixelRect>(link.in, {.max_payload_bytes = 100}),
              "receive: payload 1 of 101 bytes, expected at most 100");
    expect_still_usable(link);
}

TEST(Message, OversizedHeaderIsRefused) {
    Link link("inproc://message-oversized-header");
    send(link.out, sample({}));
    const std::size_t size = envelope(rect(1, 2, 3, 4), {}).size();
    EXPECT_EQ(refusal<v1::PixelRect>(link.in, {.max_header_bytes = 8}),
              "receive: header part of " + std::to_string(size) + " bytes, expected at most 8");
    expect_still_usable(link);
}

TEST(Message, TruncatedPayloadIsRefused) {
    Link link("inproc://message-truncated");
    link.send_raw({envelope(rect(0, 0, 1, 1), {200}), std::string(150, 'x')});
    EXPECT_EQ(refusal<v1::PixelRect>(link.in),
              "receive: payload 0 of 150 bytes, header declares 200");
    expect_still_usable(link);
}

TEST(Message, ReceiveTimesOutWhenNothingComes) {
    Link link("inproc://message-timeout");
    link.in.set(zmq::sockopt::rcvtimeo, 10);
    EXPECT_EQ(refusal<v1::PixelRect>(link.in),
              "receive: no message within the socket's receive timeout");
    link.in.set(zmq::sockopt::rcvtimeo, receive_timeout_ms);
    expect_still_usable(link);
}

}  // namespace
}  // namespace tessera::transport
