// gRPC-Web at the routes: a message frame in; message frames out, then the
// trailers as a frame of their own, with HTTP 200 also for errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sodium.h>

#include "routes_fixture.hpp"
#include "tessera/server/gzip.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::server {
namespace {

namespace v1 = tessera::v1;
using test::admin_token;
using test::Serving;
using ::testing::HasSubstr;

std::string frame(const std::string& data) { return test::length_prefixed(data); }

std::vector<test::Prefixed> frames_of(const std::string& body) {
    return test::all_length_prefixed(body);
}

class GrpcWebTest : public ::testing::Test {
protected:
    GrpcWebTest() : routes_(test::routes_on(serving_), counters_) {}

    HttpResponse call(const std::string& rpc, const std::string& body,
                      const std::string& token = admin_token) {
        HttpRequest request{"POST", "/tessera.v1." + rpc, body,
                            token.empty() ? "" : "Bearer " + token};
        request.content_type = "application/grpc-web+proto";
        return routes_.handle(request, {});
    }

    Serving serving_;
    ApiCounters counters_;
    Routes routes_;
};

TEST_F(GrpcWebTest, AUnaryCallIsItsMessageThenOkTrailers) {
    v1::CreateApplicationRequest create;
    create.set_name("web");
    const auto answer = call("Applications/CreateApplication", frame(create.SerializeAsString()));
    EXPECT_EQ(answer.status, 200);
    EXPECT_EQ(answer.content_type, "application/grpc-web+proto");
    const auto frames = frames_of(answer.body);
    ASSERT_EQ(frames.size(), 2u);
    EXPECT_EQ(frames[0].flags, 0);
    v1::Application made;
    ASSERT_TRUE(made.ParseFromString(frames[0].data));
    EXPECT_EQ(made.name(), "web");
    EXPECT_EQ(frames[1].flags, 0x80);
    EXPECT_EQ(frames[1].data, "grpc-status: 0\r\n");
}

TEST_F(GrpcWebTest, AnErrorIsTrailersAloneWithItsCodeAndMessage) {
    v1::GetSessionRequest get;
    get.set_id("s9");
    const auto unknown =
        frames_of(call("Sessions/GetSession", frame(get.SerializeAsString())).body);
    ASSERT_EQ(unknown.size(), 1u);
    EXPECT_EQ(unknown[0].flags, 0x80);
    // not_found is 5; the message's quotes are printable, so as they are.
    EXPECT_THAT(unknown[0].data, HasSubstr("grpc-status: 5\r\n"));
    EXPECT_THAT(unknown[0].data, HasSubstr("grpc-message: no session 's9'"));
    // Who asks before what: no key and a body that is no frame.
    const auto stranger = frames_of(call("Nodes/ListNodes", "garbage", "").body);
    ASSERT_EQ(stranger.size(), 1u);
    EXPECT_THAT(stranger[0].data, HasSubstr("grpc-status: 16\r\n"));
    const auto torn = frames_of(call("Nodes/ListNodes", "garb").body);
    ASSERT_EQ(torn.size(), 1u);
    EXPECT_THAT(torn[0].data, HasSubstr("grpc-status: 3\r\n"));
    EXPECT_THAT(torn[0].data, HasSubstr("one gRPC-Web message frame"));
}

TEST_F(GrpcWebTest, TheTextFormIsTheSameFramesInBase64) {
    v1::CreateApplicationRequest create;
    create.set_name("text");
    const std::string message = frame(create.SerializeAsString());
    std::string text(sodium_base64_encoded_len(message.size(), sodium_base64_VARIANT_ORIGINAL),
                     '\0');
    sodium_bin2base64(text.data(), text.size(),
                      reinterpret_cast<const unsigned char*>(message.data()), message.size(),
                      sodium_base64_VARIANT_ORIGINAL);
    text.pop_back();
    HttpRequest request{"POST", "/tessera.v1.Applications/CreateApplication", text,
                        "Bearer " + admin_token};
    request.content_type = "application/grpc-web-text";
    const auto answer = routes_.handle(request, {});
    EXPECT_EQ(answer.status, 200);
    EXPECT_EQ(answer.content_type, "application/grpc-web-text+proto");
    std::string bytes(answer.body.size(), '\0');
    std::size_t length = 0;
    ASSERT_EQ(sodium_base642bin(reinterpret_cast<unsigned char*>(bytes.data()), bytes.size(),
                                answer.body.data(), answer.body.size(), nullptr, &length, nullptr,
                                sodium_base64_VARIANT_ORIGINAL),
              0)
        << answer.body;
    bytes.resize(length);
    const auto frames = frames_of(bytes);
    ASSERT_EQ(frames.size(), 2u);
    v1::Application made;
    ASSERT_TRUE(made.ParseFromString(frames[0].data));
    EXPECT_EQ(made.name(), "text");
    EXPECT_EQ(frames[1].data, "grpc-status: 0\r\n");
    request.body = "not base64!";
    const auto refused = routes_.handle(request, {});
    EXPECT_EQ(refused.status, 200);
    EXPECT_THAT(refused.body, ::testing::Not(HasSubstr("grpc-status")))
        << "the trailers are base64 too";
}

TEST_F(GrpcWebTest, ACompressedFrameIsReadInTheGrpcEncodingItNames) {
    v1::GetSessionRequest get;
    get.set_id("s9");
    HttpRequest request{"POST", "/tessera.v1.Sessions/GetSession",
                        test::length_prefixed(gzip(get.SerializeAsString()), 1),
                        "Bearer " + admin_token};
    request.content_type = "application/grpc-web+proto";
    request.grpc_encoding = "gzip";
    // Read whole: the session it names is the one not found.
    const auto read = frames_of(routes_.handle(request, {}).body);
    ASSERT_EQ(read.size(), 1u);
    EXPECT_THAT(read[0].data, HasSubstr("grpc-status: 5\r\n"));
    EXPECT_THAT(read[0].data, HasSubstr("s9"));
    request.grpc_encoding.clear();
    const auto unnamed = frames_of(routes_.handle(request, {}).body);
    ASSERT_EQ(unnamed.size(), 1u);
    EXPECT_THAT(unnamed[0].data, HasSubstr("grpc-status: 3\r\n"));
    EXPECT_THAT(unnamed[0].data, HasSubstr("grpc-encoding"));
}

TEST_F(GrpcWebTest, AStreamIsItsMessagesThenTrailers) {
    HttpRequest request{"POST", "/tessera.v1.Sessions/WatchSession",
                        frame(R"(garbage that is no request)"), "Bearer " + admin_token};
    request.content_type = "application/grpc-web";
    const auto answer = routes_.stream(request, {});
    ASSERT_TRUE(answer && answer->body);
    EXPECT_EQ(answer->content_type, "application/grpc-web+proto");
    std::vector<std::string> sent;
    answer->body({[&](const std::string& bytes) {
                      sent.push_back(bytes);
                      return true;
                  },
                  [] { return false; }});
    ASSERT_EQ(sent.size(), 1u);
    const auto frames = frames_of(sent[0]);
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_EQ(frames[0].flags, 0x80);
    EXPECT_THAT(frames[0].data, HasSubstr("grpc-status: 3\r\n"));
}

}  // namespace
}  // namespace tessera::server
