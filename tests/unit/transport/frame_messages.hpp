// Helpers of the frame transfer tests: what a receiver expects, copies of
// messages to change one field of, and images compared field by field.
#pragma once

#include <gtest/gtest.h>

#include <vector>

#include "tessera/transport/frame_transfer.hpp"
#include "transport_images.hpp"

namespace tessera::transport::testing {

// A frame inside `destination` of one color format, with or without depth.
inline FrameExpectations expect_frame(const composite::PixelViewport& destination,
                                      composite::ColorFormat format, bool depth) {
    FrameExpectations expected;
    expected.destination = destination;
    expected.color_formats = {format};
    expected.depth = depth;
    return expected;
}

// A copy of a message's parts, since decoding leaves the message as it is
// but a test changes one field at a time.
inline FrameMessage copy_of(const FrameMessage& message) {
    FrameMessage out;
    out.header = message.header;
    for (const auto& part : message.payloads) {
        const auto bytes = payload_bytes(part);
        out.payloads.push_back(make_payload({bytes.begin(), bytes.end()}));
    }
    return out;
}

// Every field, pixels bit for bit (NaN depth equal to NaN).
inline void expect_same(const composite::Image& a, const composite::Image& b) {
    EXPECT_EQ(a.viewport, b.viewport);
    EXPECT_EQ(a.color_format, b.color_format);
    EXPECT_EQ(a.premultiplied, b.premultiplied);
    EXPECT_EQ(a.roi, b.roi);
    EXPECT_EQ(a.clear, b.clear);
    EXPECT_EQ(a.color, b.color);
    EXPECT_TRUE(same_depth_bits(a, b));
}

}  // namespace tessera::transport::testing
