// The Connect protocol's server streams at the routes: one envelope in,
// envelopes out, and the end of the stream carrying its error, also one
// that came before the first message.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "routes_fixture.hpp"
#include "tessera/server/gzip.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::server {
namespace {

namespace v1 = tessera::v1;
using json = nlohmann::json;
using test::admin_token;
using test::Agent;
using test::Serving;
using ::testing::HasSubstr;

using Envelope = test::Prefixed;

std::string envelope(const std::string& data, char flags = 0) {
    return test::length_prefixed(data, flags);
}

// One write's bytes: one envelope.
Envelope parse(const std::string& bytes) {
    const auto all = test::all_length_prefixed(bytes);
    EXPECT_EQ(all.size(), 1u) << "one write, one envelope";
    return all.empty() ? Envelope{} : all.front();
}

class ConnectStreamTest : public ::testing::Test {
protected:
    ConnectStreamTest() : routes_(test::routes_on(serving_), counters_) {}

    // The envelopes a stream wrote, until `keep` of them, then the client
    // is gone.
    std::vector<Envelope> run(const std::string& rpc, const std::string& content_type,
                              const std::string& body, const std::string& token = admin_token,
                              std::size_t keep = 16) {
        HttpRequest request{"POST", "/tessera.v1.Sessions/" + rpc, body,
                            token.empty() ? "" : "Bearer " + token};
        request.content_type = content_type;
        return run(request, keep);
    }

    std::vector<Envelope> run(const HttpRequest& request, std::size_t keep = 16) {
        const auto answer = routes_.stream(request, {"127.0.0.1:1"});
        EXPECT_TRUE(answer && answer->body) << request.target << " " << request.content_type;
        if (!answer || !answer->body) return {};
        EXPECT_EQ(answer->content_type, request.content_type);
        std::vector<Envelope> sent;
        answer->body({[&](const std::string& bytes) {
                          sent.push_back(parse(bytes));
                          return true;
                      },
                      [&] { return sent.size() >= keep; }});
        return sent;
    }

    Serving serving_;
    ApiCounters counters_;
    Routes routes_;
};

TEST_F(ConnectStreamTest, AStreamIsItsMessagesThenAnEmptyEnd) {
    Agent agent(serving_.endpoint());
    ASSERT_EQ(routes_
                  .handle({"POST", "/v1/sessions", R"({"config":"1-window","scene":"sphere"})",
                           "Bearer " + admin_token},
                          {})
                  .status,
              201);
    // JSON: the session as the first message; the client leaves after it.
    const auto sent =
        run("WatchSession", "application/connect+json", envelope(R"({"id":"s1"})"), admin_token, 1);
    ASSERT_EQ(sent.size(), 2u);
    EXPECT_EQ(sent[0].flags, 0);
    const auto first = json::parse(sent[0].data);
    EXPECT_EQ(first["session"]["id"], "s1");
    EXPECT_EQ(first["session"]["state"], "starting");
    EXPECT_EQ(sent[1].flags, 2);
    EXPECT_EQ(json::parse(sent[1].data), json::object());
    // Binary protobuf alike.
    v1::WatchSessionRequest watch;
    watch.set_id("s1");
    const auto binary = run("WatchSession", "application/connect+proto",
                            envelope(watch.SerializeAsString()), admin_token, 1);
    ASSERT_EQ(binary.size(), 2u);
    v1::WatchSessionResponse response;
    ASSERT_TRUE(response.ParseFromString(binary[0].data));
    EXPECT_EQ(response.session().id(), "s1");
    EXPECT_EQ(binary[1].flags, 2);
}

TEST_F(ConnectStreamTest, AnErrorIsTheEndOfTheStreamEvenBeforeItsFirstMessage) {
    const auto end_of = [](const std::vector<Envelope>& sent) {
        EXPECT_EQ(sent.size(), 1u);
        EXPECT_EQ(sent.empty() ? -1 : sent.back().flags, 2);
        return sent.empty() ? json() : json::parse(sent.back().data)["error"];
    };
    const std::string s9 = envelope(R"({"id":"s9"})");
    const auto unknown = end_of(run("WatchFrames", "application/connect+json", s9));
    EXPECT_EQ(unknown["code"], "not_found");
    EXPECT_THAT(unknown["message"].get<std::string>(), HasSubstr("s9"));
    // Who asks before what: no key, a body that is no envelope.
    const auto stranger = end_of(run("WatchFrames", "application/connect+json", "garbage", ""));
    EXPECT_EQ(stranger["code"], "unauthenticated");
    const auto torn = end_of(run("WatchFrames", "application/connect+json", s9.substr(0, 8)));
    EXPECT_EQ(torn["code"], "invalid_argument");
    EXPECT_THAT(torn["message"].get<std::string>(), HasSubstr("one Connect envelope"));
    // A compressed envelope with no compression named.
    const auto squeezed = end_of(run("WatchFrames", "application/connect+json", envelope("{}", 1)));
    EXPECT_EQ(squeezed["code"], "invalid_argument");
    EXPECT_THAT(squeezed["message"].get<std::string>(), HasSubstr("Connect-Content-Encoding"));
    const auto unknown_field =
        end_of(run("WatchFrames", "application/connect+json", envelope(R"({"idd":"s1"})")));
    EXPECT_EQ(unknown_field["code"], "invalid_argument");
}

TEST_F(ConnectStreamTest, ACompressedRequestIsReadInTheEncodingItNames) {
    HttpRequest request{"POST", "/tessera.v1.Sessions/WatchFrames",
                        envelope(gzip(R"({"id":"s9"})"), 1), "Bearer " + admin_token};
    request.content_type = "application/connect+json";
    request.connect_content_encoding = "gzip";
    // Read whole: the session it names is the one not found.
    const auto read = run(request);
    ASSERT_EQ(read.size(), 1u);
    const auto error = json::parse(read[0].data)["error"];
    EXPECT_EQ(error["code"], "not_found");
    EXPECT_THAT(error["message"].get<std::string>(), HasSubstr("s9"));
    request.connect_content_encoding = "br";
    const auto other = run(request);
    ASSERT_EQ(other.size(), 1u);
    EXPECT_EQ(json::parse(other[0].data)["error"]["code"], "unimplemented");
    EXPECT_THAT(json::parse(other[0].data)["error"]["message"].get<std::string>(),
                HasSubstr("expected gzip or identity"));
}

TEST_F(ConnectStreamTest, TheUnaryFormOfAStreamIsUnsupportedMedia) {
    HttpRequest request{"POST", "/tessera.v1.Sessions/WatchFrames", R"({"id":"s1"})",
                        "Bearer " + admin_token};
    request.content_type = "application/json";
    EXPECT_FALSE(routes_.stream(request, {}));
    const auto refused = routes_.handle(request, {});
    EXPECT_EQ(refused.status, 415);
    EXPECT_THAT(refused.body, HasSubstr("application/connect+proto"));
}

}  // namespace
}  // namespace tessera::server
