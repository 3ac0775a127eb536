#include "tessera/composite/codec_header.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <vector>

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

std::vector<std::uint8_t> encoding(const EncodedHeader& header, std::size_t payload_bytes) {
    std::vector<std::uint8_t> out(encoded_header_size + payload_bytes, 0xab);
    write_header(header,
                 std::span<std::uint8_t, encoded_header_size>(out.data(), encoded_header_size));
    return out;
}

std::string read_error(std::span<const std::uint8_t> bytes) {
    try {
        read_header(bytes);
    } catch (const CodecError& e) {
        return e.what();
    }
    return "no error";
}

const EncodedHeader sample{.codec = CodecKind::zstd,
                           .shape = {PlaneFormat::rgba16f, 1280, 1024},
                           .detail = 7,
                           .payload_size = 5};

TEST(CodecHeader, RoundTripsEveryField) {
    const auto bytes = encoding(sample, 5);
    const EncodedHeader read = read_header(bytes);
    EXPECT_EQ(read.codec, CodecKind::zstd);
    EXPECT_EQ(read.shape, sample.shape);
    EXPECT_EQ(read.detail, 7);
    EXPECT_EQ(read.payload_size, 5u);
}

TEST(CodecHeader, LayoutIsLittleEndianAtFixedOffsets) {
    const auto bytes = encoding(sample, 5);
    const std::array<std::uint8_t, encoded_header_size> expected = {
        'T',  'S',  'P', 'L', 1, 4, 2, 7,   // magic, version, zstd, rgba16f, detail
        0x00, 0x05, 0,   0,                 // width 1280
        0x00, 0x04, 0,   0,                 // height 1024
        5,    0,    0,   0,   0, 0, 0, 0};  // payload size
    EXPECT_TRUE(std::equal(expected.begin(), expected.end(), bytes.begin()));
}

TEST(CodecHeader, TruncatedHeader) {
    const auto bytes = encoding(sample, 5);
    EXPECT_EQ(read_error(std::span(bytes).first(23)),
              "header read: truncated: got 23 bytes, expected at least 24");
}

TEST(CodecHeader, BadMagic) {
    auto bytes = encoding(sample, 5);
    bytes[0] = 'X';
    EXPECT_THAT(read_error(bytes), HasSubstr("bad magic"));
}

TEST(CodecHeader, UnknownVersion) {
    auto bytes = encoding(sample, 5);
    bytes[4] = 2;
    EXPECT_EQ(read_error(bytes), "header read: version 2, expected 1");
}

TEST(CodecHeader, UnknownCodec) {
    auto bytes = encoding(sample, 5);
    bytes[5] = 0;
    EXPECT_EQ(read_error(bytes), "header read: unknown codec 0, expected 1 to 6");
    bytes[5] = 7;
    EXPECT_EQ(read_error(bytes), "header read: unknown codec 7, expected 1 to 6");
}

TEST(CodecHeader, UnknownFormat) {
    auto bytes = encoding(sample, 5);
    bytes[6] = 9;
    EXPECT_EQ(read_error(bytes), "header read: unknown plane format 9, expected 1 to 6");
}

TEST(CodecHeader, PayloadShorterThanDeclared) {
    const auto bytes = encoding(sample, 4);
    EXPECT_EQ(read_error(bytes), "header read: truncated: header declares 5 payload bytes, got 4");
}

TEST(CodecHeader, HugeDeclaredPayloadIsTruncationNotAnAllocation) {
    EncodedHeader huge = sample;
    huge.payload_size = ~std::uint64_t{0};
    const auto bytes = encoding(huge, 5);
    EXPECT_EQ(read_error(bytes),
              "header read: truncated: header declares 18446744073709551615 payload bytes, got 5");
}

TEST(CodecHeader, TrailingBytesAfterThePayload) {
    const auto bytes = encoding(sample, 6);
    EXPECT_EQ(read_error(bytes),
              "header read: trailing bytes: header declares 5 payload bytes, got 6");
}

}  // namespace
}  // namespace tessera::composite
