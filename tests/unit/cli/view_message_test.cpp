// The WebSocket's frame messages taken apart, every malformed one refused
// with the part that is wrong; acks and quality requests as the server
// reads them.
#include "view_message.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace tessera::cli {
namespace {

using json = nlohmann::json;
using ::testing::HasSubstr;

// As the server frames one: the header's length big-endian, the header,
// the file.
std::string message(const std::string& header, const std::string& image) {
    const auto n = static_cast<std::uint32_t>(header.size());
    std::string out;
    for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((n >> shift) & 0xff);
    return out + header + image;
}

std::string refusal(const std::string& bytes) {
    try {
        parse_frame_message(bytes);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "accepted";
}

TEST(FrameMessage, TakesApartTheHeaderAndTheImage) {
    const std::string bytes = message(
        R"({"frame":12,"width":320,"height":240,"format":"png","still":true})", "\x89PNG..");
    const FrameMessage m = parse_frame_message(bytes);
    EXPECT_EQ(m.header.frame, 12u);
    EXPECT_EQ(m.header.width, 320);
    EXPECT_EQ(m.header.height, 240);
    EXPECT_EQ(m.header.format, ImageFormat::png);
    EXPECT_TRUE(m.header.still);
    EXPECT_EQ(m.image, "\x89PNG..");
}

TEST(FrameMessage, AHeaderLongerThan255BytesKeepsAllFourLengthBytes) {
    const std::string pad(300, ' ');
    const std::string bytes = message(
        R"({"frame":1,"width":2,"height":3,"format":"jpeg","still":false)" + pad + "}", "img");
    const FrameMessage m = parse_frame_message(bytes);
    EXPECT_EQ(m.header.format, ImageFormat::jpeg);
    EXPECT_FALSE(m.header.still);
    EXPECT_EQ(m.image, "img");
}

TEST(FrameMessage, RefusesAMessageShorterThanItsLength) {
    EXPECT_EQ(refusal("ab"),
              "frame message: got 2 bytes, expected at least 4 (the header's length)");
    EXPECT_EQ(refusal(std::string("\0\0\1\0{}", 6)),
              "frame message: header length 256 but only 2 bytes follow");
}

TEST(FrameMessage, RefusesAHeaderThatIsNoJsonObject) {
    EXPECT_THAT(refusal(message("{frame", "x")), HasSubstr("header: not JSON"));
    EXPECT_EQ(refusal(message("[1]", "x")), "frame message: header: got [1], expected an object");
}

TEST(FrameMessage, NamesTheFieldThatIsMissingOrWrong) {
    EXPECT_EQ(refusal(message(R"({"width":1,"height":1,"format":"png"})", "x")),
              "frame message: header.frame: got none, expected a frame number");
    EXPECT_EQ(refusal(message(R"({"frame":1,"width":0,"height":1,"format":"png"})", "x")),
              "frame message: header.width: got 0, expected a positive integer");
    EXPECT_EQ(refusal(message(R"({"frame":1,"width":1,"height":-4,"format":"png"})", "x")),
              "frame message: header.height: got -4, expected a positive integer");
    EXPECT_EQ(refusal(message(R"({"frame":1,"width":1,"height":1,"format":"gif"})", "x")),
              "frame message: header.format: got \"gif\", expected \"jpeg\" or \"png\"");
    EXPECT_EQ(refusal(message(R"({"frame":1,"width":1,"height":1,"format":"png","still":1})", "x")),
              "frame message: header.still: got 1, expected true or false");
}

TEST(FrameMessage, RefusesAFrameWithoutAnImage) {
    EXPECT_EQ(refusal(message(R"({"frame":7,"width":1,"height":1,"format":"png"})", "")),
              "frame message: frame 7: no image");
}

TEST(AckMessage, NamesTheFrameShown) {
    EXPECT_EQ(json::parse(ack_message(41)), json::parse(R"({"ack":41})"));
}

TEST(QualityMessage, CarriesTheFormatsSetAndNothingWhenNoneIs) {
    EXPECT_EQ(json::parse(quality_message(std::nullopt, "png")),
              json::parse(R"({"quality":{"still":"png"}})"));
    EXPECT_EQ(json::parse(quality_message("jpeg:40/2", "jpeg:95")),
              json::parse(R"({"quality":{"interactive":"jpeg:40/2","still":"jpeg:95"}})"));
    EXPECT_EQ(quality_message(std::nullopt, std::nullopt), "");
}

}  // namespace
}  // namespace tessera::cli
