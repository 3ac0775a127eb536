#include "tessera/server/http_routes.hpp"

#include <gmock/gmock.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <thread>
#include <zmq.hpp>

#include "routes_fixture.hpp"
#include "tessera/server/control_server.hpp"
#include "tessera/server/credentials.hpp"
#include "tessera/server/gzip.hpp"
#include "tessera/server/protocol.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::server {
namespace {

namespace v1 = tessera::v1;
namespace pb = google::protobuf;
using json = nlohmann::json;
using std::chrono::milliseconds;
using test::admin_token;
using test::Agent;
using test::join_token;
using test::Serving;
using test::SilentRoutes;
using ::testing::HasSubstr;
using ::testing::StartsWith;

class HttpRoutesTest : public ::testing::Test {
protected:
    HttpRoutesTest() : routes_(options(), counters_) {}

    RoutesOptions options() {
        RoutesOptions o = test::routes_on(serving_);
        o.web = std::filesystem::path(TESSERA_SOURCE_DIR) / "web";
        return o;
    }

    HttpResponse call(const std::string& method, const std::string& target,
                      const std::string& body = {}) {
        return routes_.handle({method, target, body, "Bearer " + admin_token}, {"127.0.0.1:1"});
    }

    Serving serving_;
    ApiCounters counters_;
    Routes routes_;
};

const std::string sphere_on_one_window = R"({"config":"1-window","scene":"sphere"})";

TEST_F(HttpRoutesTest, EveryRpcOfTheServicesHasARestPathAndEveryRouteAnRpcOfThem) {
    const auto* pool = google::protobuf::DescriptorPool::generated_pool();
    std::set<std::string> served;
    for (const auto& route : routes_.table()) {
        if (route.rpc.empty()) {
            // The plain endpoints and the streams, which are no rpc.
            EXPECT_THAT(route.path, ::testing::AnyOf("/healthz", "/metrics", "/v1/sessions/{id}/ws",
                                                     "/v1/sessions/{id}/stream.mjpeg"));
            continue;
        }
        const auto slash = route.rpc.find('/');
        ASSERT_NE(slash, std::string::npos) << route.rpc;
        const auto* service = pool->FindServiceByName(route.rpc.substr(0, slash));
        ASSERT_NE(service, nullptr) << route.rpc;
        EXPECT_NE(service->FindMethodByName(route.rpc.substr(slash + 1)), nullptr) << route.rpc;
        served.insert(route.rpc);
    }
    for (const char* name : {"tessera.v1.Applications", "tessera.v1.Reservations",
                             "tessera.v1.Samples", "tessera.v1.Nodes", "tessera.v1.Sessions"}) {
        const auto* service = pool->FindServiceByName(name);
        ASSERT_NE(service, nullptr);
        for (int m = 0; m < service->method_count(); ++m) {
            const std::string rpc = std::string(name) + "/" + service->method(m)->name();
            if (service->method(m)->server_streaming()) {
                // A stream has no REST path, and its Connect path takes the
                // protocol's streaming form alone.
                EXPECT_FALSE(served.count(rpc)) << rpc;
                const auto refused = call("POST", "/" + rpc, "{}");
                EXPECT_EQ(refused.status, 415) << rpc;
                EXPECT_THAT(refused.body, HasSubstr("application/connect+proto")) << rpc;
                continue;
            }
            EXPECT_TRUE(served.count(rpc)) << rpc;
        }
    }
}

// The paths and methods of api/openapi.yaml: paths two spaces in under
// `paths:`, their methods four.
std::set<std::pair<std::string, std::string>> openapi_routes() {
    std::ifstream in(std::filesystem::path(TESSERA_SOURCE_DIR) / "api/openapi.yaml");
    EXPECT_TRUE(in) << "api/openapi.yaml";
    std::set<std::pair<std::string, std::string>> routes;
    static const std::regex path(R"(^  (/[^:]*):\s*$)");
    static const std::regex method(R"(^    (get|put|post|delete|patch):\s*$)");
    bool in_paths = false;
    std::string current;
    for (std::string line; std::getline(in, line);) {
        if (!line.empty() && line[0] != ' ' && line[0] != '#') in_paths = line == "paths:";
        if (!in_paths) continue;
        std::smatch m;
        if (std::regex_match(line, m, path)) {
            current = m[1];
        } else if (std::regex_match(line, m, method) && !current.empty()) {
            std::string verb = m[1];
            for (auto& c : verb) c = char(std::toupper(static_cast<unsigned char>(c)));
            routes.emplace(verb, current);
        }
    }
    return routes;
}

TEST_F(HttpRoutesTest, OpenApiDescribesEveryRestRouteAndNoOther) {
    std::set<std::pair<std::string, std::string>> table;
    for (const auto& route : routes_.table()) table.emplace(route.method, route.path);
    EXPECT_EQ(openapi_routes(), table);
}

TEST_F(HttpRoutesTest, WebPageFilesAreServedWithoutAKeyAndNothingOutsideTheirFolder) {
    const auto page = routes_.handle({"GET", "/", "", ""}, {});
    EXPECT_EQ(page.status, 200);
    EXPECT_EQ(page.content_type, "text/html; charset=utf-8");
    EXPECT_NE(page.body.find("<html"), std::string::npos);
    EXPECT_EQ(routes_.handle({"GET", "/index.html", "", ""}, {}).body, page.body);
    for (const char* outside : {"/../CMakeLists.txt", "/%2e%2e/CMakeLists.txt", "/.hidden.js",
                                "/missing.js", "/index.html/x", "/CMakeLists.txt"}) {
        EXPECT_EQ(routes_.handle({"GET", outside, "", ""}, {}).status, 404) << outside;
    }
    EXPECT_EQ(routes_.handle({"POST", "/", "", ""}, {}).status, 404);
}

TEST_F(HttpRoutesTest, UnknownPathIsNotFound) {
    const auto response = call("GET", "/v1/nope");
    EXPECT_EQ(response.status, 404);
    EXPECT_EQ(response.content_type, "application/json");
    EXPECT_EQ(response.body, R"({"code":"not_found","message":"no route GET /v1/nope"})");
}

TEST_F(HttpRoutesTest, KnownPathUnderAnotherMethodIsMethodNotAllowedWithWhatIsAllowed) {
    const auto nodes = call("PUT", "/v1/nodes");
    EXPECT_EQ(nodes.status, 405);
    EXPECT_EQ(nodes.body, R"({"code":"unimplemented","message":"PUT /v1/nodes: expected GET"})");
    const auto session = call("PATCH", "/v1/sessions/s1");
    EXPECT_EQ(session.status, 405);
    EXPECT_EQ(session.headers,
              (std::vector<std::pair<std::string, std::string>>{{"Allow", "GET, DELETE"}}));
    // GET only for methods without side effects.
    const auto connect = call("GET", "/tessera.v1.Sessions/CreateSession");
    EXPECT_EQ(connect.status, 405);
    EXPECT_EQ(connect.body,
              R"({"code":"unimplemented","message":"GET /tessera.v1.Sessions/CreateSession: )"
              R"(expected POST"})");
    EXPECT_THAT(call("PUT", "/tessera.v1.Nodes/ListNodes").body, HasSubstr("expected POST or GET"));
}

TEST_F(HttpRoutesTest, ConnectPathOfNoMethodIsNotFound) {
    const auto response = call("POST", "/tessera.v1.Sessions/Explode");
    EXPECT_EQ(response.status, 404);
    EXPECT_EQ(response.body,
              R"({"code":"not_found","message":"no route POST /tessera.v1.Sessions/Explode"})");
}

TEST_F(HttpRoutesTest, BodyThatIsNoJsonObjectIsInvalid) {
    const auto broken = call("POST", "/v1/sessions", "{\"config\":");
    EXPECT_EQ(broken.status, 400);
    EXPECT_THAT(json::parse(broken.body)["message"].get<std::string>(),
                StartsWith("body: not JSON: "));
    const auto array = call("POST", "/v1/sessions", "[1, 2]");
    EXPECT_EQ(array.status, 400);
    EXPECT_EQ(array.body,
              R"({"code":"invalid_argument","message":"body: a JSON array, expected an object"})");
}

TEST_F(HttpRoutesTest, UnknownFieldIsRejectedByName) {
    const auto response =
        call("POST", "/v1/sessions", R"({"config":"1-window","scene":"sphere","colour":"red"})");
    EXPECT_EQ(response.status, 400);
    EXPECT_EQ(
        response.body,
        R"({"code":"invalid_argument","field":"colour","message":"colour: unknown field of CreateSessionRequest"})");
}

TEST_F(HttpRoutesTest, UnknownNestedFieldIsNamedByItsPath) {
    const auto response = call("PUT", "/v1/sessions/s1/camera", R"({"position":{"x":1,"w":2}})");
    EXPECT_EQ(response.status, 400);
    EXPECT_EQ(
        response.body,
        R"({"code":"invalid_argument","field":"position.w","message":"position.w: unknown field of Vec3"})");
}

TEST_F(HttpRoutesTest, UnknownQueryParameterIsRejectedByName) {
    const auto response = call("GET", "/v1/sessions/s1/frame.png?afterr=3");
    EXPECT_EQ(response.status, 400);
    EXPECT_EQ(
        response.body,
        R"({"code":"invalid_argument","field":"afterr","message":"afterr: unknown query parameter of GetFrameRequest"})");
}

TEST_F(HttpRoutesTest, FieldGivenTwiceIsRefusedNotOverridden) {
    const auto again = call("GET", "/v1/sessions/s1/frame.png?id=s2");
    EXPECT_EQ(again.status, 400);
    EXPECT_EQ(
        again.body,
        R"({"code":"invalid_argument","field":"id","message":"id: given in the query and again in the path"})");
    const auto format = call("GET", "/v1/sessions/s1/frame.png?format=jpeg");
    EXPECT_EQ(format.status, 400);
    EXPECT_EQ(json::parse(format.body)["field"], "format");
    const auto repeated = call("GET", "/v1/sessions/s1/frame.png?after=1&after=2");
    EXPECT_EQ(repeated.status, 400);
    EXPECT_EQ(json::parse(repeated.body)["message"],
              "after: given in the query and again in the query");
    const auto body = call("PUT", "/v1/sessions/s1/camera", R"({"id":"s2","zoom":2})");
    EXPECT_EQ(body.status, 400);
    EXPECT_EQ(json::parse(body.body)["message"], "id: given in the body and again in the path");
}

TEST_F(HttpRoutesTest, ValueOfTheWrongTypeNamesItsField) {
    const auto response = call("POST", "/v1/sessions", R"({"config":"1-window","width":"wide"})");
    EXPECT_EQ(response.status, 400);
    const auto body = json::parse(response.body);
    EXPECT_EQ(body["code"], "invalid_argument");
    EXPECT_EQ(body["field"], "width");
}

TEST_F(HttpRoutesTest, JsonNamesInCamelCaseAreTheSameFields) {
    const auto response = call("POST", "/v1/sessions", R"({"configText":"x","config":"y"})");
    EXPECT_EQ(response.status, 400);
    EXPECT_EQ(json::parse(response.body)["message"],
              "config, config_text: expected exactly one of the two");
}

TEST_F(HttpRoutesTest, UnknownSessionIsNotFoundOnBothPaths) {
    const auto rest = call("GET", "/v1/sessions/s9");
    EXPECT_EQ(rest.status, 404);
    EXPECT_EQ(rest.body, R"({"code":"not_found","field":"id","message":"no session 's9'"})");
    const auto connect = call("POST", "/tessera.v1.Sessions/GetSession", R"({"id":"s9"})");
    EXPECT_EQ(connect.status, rest.status);
    EXPECT_EQ(connect.body, rest.body);
    const auto frame = call("GET", "/v1/sessions/s9/frame.png");
    EXPECT_EQ(frame.status, 404);
    EXPECT_EQ(frame.body, R"({"code":"not_found","field":"id","message":"no session 's9'"})");
    EXPECT_EQ(call("DELETE", "/v1/sessions/s9").status, 404);
    EXPECT_EQ(call("PUT", "/v1/sessions/s9/camera", R"({"zoom":2})").status, 404);
}

TEST_F(HttpRoutesTest, SampleNamesAreWordsNotPaths) {
    const auto path =
        call("POST", "/v1/sessions", R"({"config":"../CMakeLists","scene":"sphere"})");
    EXPECT_EQ(path.status, 400);
    EXPECT_EQ(
        path.body,
        R"({"code":"invalid_argument","field":"config","message":"config \"../CMakeLists\": expected the name of a sample config"})");
    const auto missing = call("POST", "/v1/sessions", R"({"config":"1-window","scene":"teapot"})");
    EXPECT_EQ(missing.status, 400);
    EXPECT_EQ(json::parse(missing.body)["field"], "scene");
    EXPECT_THAT(json::parse(missing.body)["message"].get<std::string>(),
                StartsWith("scene \"teapot\": no sample scene teapot.json in "));
}

TEST_F(HttpRoutesTest, ConfigTextThatDoesNotParseIsInvalidWithItsPlace) {
    const auto response = call("POST", "/v1/sessions",
                               R"({"config_text":"server { config { bogus } }","scene":"sphere"})");
    EXPECT_EQ(response.status, 400);
    EXPECT_THAT(json::parse(response.body)["message"].get<std::string>(),
                StartsWith("config_text:1:"));
}

TEST_F(HttpRoutesTest, SessionWithoutFreePipesIsAborted) {
    const auto response = call("POST", "/v1/sessions", sphere_on_one_window);
    EXPECT_EQ(response.status, 409);
    const auto body = json::parse(response.body);
    EXPECT_EQ(body["code"], "aborted");
    EXPECT_THAT(body["message"].get<std::string>(), HasSubstr("needs 1 pipe(s) on one agent"));
}

TEST_F(HttpRoutesTest, SessionLifeOnAnAgent) {
    Agent agent(serving_.endpoint());
    const auto created = call("POST", "/v1/sessions", sphere_on_one_window);
    ASSERT_EQ(created.status, 201) << created.body;
    const auto session = json::parse(created.body);
    EXPECT_EQ(session["id"], "s1");
    EXPECT_EQ(session["state"], "starting");
    EXPECT_EQ(session["latency"], 1);

    // The agent's one pipe is taken now.
    const auto second = call("POST", "/tessera.v1.Sessions/CreateSession", sphere_on_one_window);
    EXPECT_EQ(second.status, 409);
    const auto nodes = json::parse(call("GET", "/v1/nodes").body);
    ASSERT_EQ(nodes["nodes"].size(), 1u);
    EXPECT_EQ(nodes["nodes"][0]["name"], "vm1");
    EXPECT_EQ(nodes["nodes"][0]["state"], "alive");
    EXPECT_EQ(nodes["nodes"][0]["pipes"][0]["state"], "busy");
    EXPECT_EQ(nodes["nodes"][0]["pipes"][0]["holder"], "s1");

    const auto listed = json::parse(call("GET", "/v1/sessions").body);
    ASSERT_EQ(listed["sessions"].size(), 1u);
    EXPECT_EQ(listed["sessions"][0], session);

    const auto camera = call("PUT", "/v1/sessions/s1/camera", R"({"zoom":2,"azimuth":90})");
    ASSERT_EQ(camera.status, 200) << camera.body;
    // Frame 0 has not been planned: it is the first with this camera.
    EXPECT_EQ(json::parse(camera.body)["frame"], "0");
    const auto zero = call("PUT", "/v1/sessions/s1/camera", R"({"zoom":0})");
    EXPECT_EQ(zero.status, 400);
    EXPECT_EQ(
        zero.body,
        R"({"code":"invalid_argument","field":"zoom","message":"zoom 0: expected a factor from 1e-06 to 1000000"})");

    const auto stats = call("GET", "/v1/sessions/s1/stats");
    EXPECT_EQ(stats.status, 200);
    EXPECT_EQ(json::parse(stats.body)["frames_done"], "0");

    const auto closed = call("DELETE", "/v1/sessions/s1");
    EXPECT_EQ(closed.status, 200);
    EXPECT_EQ(json::parse(closed.body)["state"], "closed");
    const auto late = call("PUT", "/v1/sessions/s1/camera", R"({"zoom":2})");
    EXPECT_EQ(late.status, 400);
    EXPECT_EQ(late.body, R"({"code":"failed_precondition","message":"session s1 is closed"})");
}

TEST_F(HttpRoutesTest, ConnectAndRestGiveTheSameAnswer) {
    Agent agent(serving_.endpoint());
    ASSERT_EQ(call("POST", "/v1/sessions", sphere_on_one_window).status, 201);
    const auto rest = call("GET", "/v1/sessions/s1");
    const auto connect = call("POST", "/tessera.v1.Sessions/GetSession", R"({"id":"s1"})");
    EXPECT_EQ(rest.status, 200);
    EXPECT_EQ(connect.status, 200);
    EXPECT_EQ(connect.body, rest.body);
    // The same but for the time since the agent's last message.
    auto nodes = [](const HttpResponse& response) {
        auto body = json::parse(response.body);
        for (auto& node : body["nodes"]) node.erase("last_seen_ms_ago");
        return body;
    };
    EXPECT_EQ(nodes(call("POST", "/tessera.v1.Nodes/ListNodes", "{}")),
              nodes(call("GET", "/v1/nodes")));
}

// Connect clients in most languages speak binary protobuf by default.
TEST_F(HttpRoutesTest, ConnectSpeaksBinaryProtobufAsItsClientsDo) {
    Agent agent(serving_.endpoint());
    ASSERT_EQ(call("POST", "/v1/sessions", sphere_on_one_window).status, 201);
    v1::GetSessionRequest asked;
    asked.set_id("s1");
    HttpRequest request{"POST", "/tessera.v1.Sessions/GetSession", asked.SerializeAsString(),
                        "Bearer " + admin_token};
    request.content_type = "application/proto";
    request.connect_protocol_version = "1";
    const auto binary = routes_.handle(request, {"127.0.0.1:1"});
    ASSERT_EQ(binary.status, 200) << binary.body;
    EXPECT_EQ(binary.content_type, "application/proto");
    v1::Session got;
    ASSERT_TRUE(got.ParseFromString(binary.body));
    v1::Session rest;
    ASSERT_TRUE(pb::util::JsonStringToMessage(call("GET", "/v1/sessions/s1").body, &rest).ok());
    EXPECT_TRUE(pb::util::MessageDifferencer::Equals(got, rest))
        << got.DebugString() << " vs " << rest.DebugString();
    // JSON named so, with a charset, is JSON.
    request.content_type = "application/json; charset=utf-8";
    request.body = R"({"id":"s1"})";
    const auto json_answer = routes_.handle(request, {"127.0.0.1:1"});
    EXPECT_EQ(json_answer.status, 200) << json_answer.body;
    EXPECT_EQ(json_answer.content_type, "application/json");
}

TEST_F(HttpRoutesTest, ConnectBodiesAreGzipBothWaysWhereTheClientAsks) {
    Agent agent(serving_.endpoint());
    ASSERT_EQ(call("POST", "/v1/sessions", sphere_on_one_window).status, 201);
    HttpRequest request{"POST", "/tessera.v1.Sessions/GetSession", gzip(R"({"id":"s1"})"),
                        "Bearer " + admin_token};
    request.content_type = "application/json";
    request.content_encoding = "gzip";
    request.accept_encoding = "br;q=1.0, gzip;q=0.5";
    const auto packed = routes_.handle(request, {"127.0.0.1:1"});
    ASSERT_EQ(packed.status, 200) << packed.body;
    const auto encoding =
        std::find(packed.headers.begin(), packed.headers.end(),
                  std::pair<std::string, std::string>{"Content-Encoding", "gzip"});
    ASSERT_NE(encoding, packed.headers.end()) << "a session's answer is over a KiB";
    EXPECT_EQ(gunzip(packed.body, 1 << 20), call("GET", "/v1/sessions/s1").body);
    // gzip;q=0 declines it.
    request.accept_encoding = "gzip;q=0";
    const auto plain = routes_.handle(request, {"127.0.0.1:1"});
    EXPECT_EQ(plain.body, call("GET", "/v1/sessions/s1").body);
    request.content_encoding = "br";
    const auto unknown = routes_.handle(request, {"127.0.0.1:1"});
    EXPECT_EQ(unknown.status, 501) << unknown.body;
    EXPECT_THAT(unknown.body, HasSubstr("expected gzip or identity"));
}

TEST_F(HttpRoutesTest, ConnectGetCallsAMethodWithoutSideEffectsWithTheMessageInTheQuery) {
    Agent agent(serving_.endpoint());
    ASSERT_EQ(call("POST", "/v1/sessions", sphere_on_one_window).status, 201);
    const auto rest = call("GET", "/v1/sessions/s1");
    const auto json_get =
        call("GET",
             "/tessera.v1.Sessions/"
             "GetSession?connect=v1&encoding=json&message=%7B%22id%22%3A%22s1%22%7D");
    EXPECT_EQ(json_get.status, 200) << json_get.body;
    EXPECT_EQ(json_get.body, rest.body);
    // Binary protobuf, URL-safe base64 without padding: "\x0a\x02s1" is CgJzMQ.
    const auto proto_get =
        call("GET", "/tessera.v1.Sessions/GetSession?encoding=proto&base64=1&message=CgJzMQ");
    ASSERT_EQ(proto_get.status, 200) << proto_get.body;
    EXPECT_EQ(proto_get.content_type, "application/proto");
    v1::Session got;
    ASSERT_TRUE(got.ParseFromString(proto_get.body));
    EXPECT_EQ(got.id(), "s1");
    // An empty message: the request's defaults.
    EXPECT_EQ(call("GET", "/tessera.v1.Nodes/ListNodes?encoding=json").status, 200);
    EXPECT_THAT(call("GET", "/tessera.v1.Nodes/ListNodes").body,
                HasSubstr("a Connect GET names its codec"));
    EXPECT_THAT(call("GET", "/tessera.v1.Nodes/ListNodes?encoding=json&id=3").body,
                HasSubstr("id: not a query parameter of a Connect GET"));
    EXPECT_THAT(
        call("GET", "/tessera.v1.Nodes/ListNodes?encoding=proto&base64=1&message=%25%25").body,
        HasSubstr("message: not URL-safe base64"));
}

TEST_F(HttpRoutesTest, ConnectRefusesWhatItCannotReadSayingWhy) {
    auto connect = [&](std::string content_type, std::string version, std::string body) {
        HttpRequest request{"POST", "/tessera.v1.Nodes/ListNodes", std::move(body),
                            "Bearer " + admin_token};
        request.content_type = std::move(content_type);
        request.connect_protocol_version = std::move(version);
        return routes_.handle(request, {"127.0.0.1:1"});
    };
    const auto xml = connect("application/xml", "1", "<a/>");
    EXPECT_EQ(xml.status, 415);
    EXPECT_THAT(xml.body, HasSubstr("expected application/json or application/proto"));
    const auto version = connect("application/proto", "2", "");
    EXPECT_EQ(version.status, 400);
    EXPECT_EQ(json::parse(version.body).value("message", ""),
              "Connect-Protocol-Version: got \"2\", expected 1");
    const auto garbage = connect("application/proto", "1", "\xff\xff\xff");
    EXPECT_EQ(garbage.status, 400);
    EXPECT_THAT(garbage.body, HasSubstr("not a tessera.v1.ListNodesRequest in binary protobuf"));
    EXPECT_EQ(garbage.content_type, "application/json") << "Connect's errors are JSON";
}

TEST_F(HttpRoutesTest, HealthzAnswersWhenTheControlLoopDoes) {
    const auto response = call("GET", "/healthz");
    EXPECT_EQ(response.status, 200);
    EXPECT_EQ(response.body, R"({"status":"serving"})");
}

TEST_F(HttpRoutesTest, MetricsCountSessionsPipesAndResponses) {
    Agent agent(serving_.endpoint());
    counters_.count(200);
    counters_.count(404);
    counters_.count(404);
    ASSERT_EQ(call("POST", "/v1/sessions", sphere_on_one_window).status, 201);
    const auto response = call("GET", "/metrics");
    EXPECT_EQ(response.status, 200);
    EXPECT_THAT(response.content_type, StartsWith("text/plain"));
    EXPECT_THAT(response.body, HasSubstr("\ntessera_sessions{state=\"starting\"} 1\n"));
    EXPECT_THAT(response.body, HasSubstr("\ntessera_sessions{state=\"running\"} 0\n"));
    EXPECT_THAT(response.body, HasSubstr("\ntessera_frames_done_total 0\n"));
    EXPECT_THAT(response.body, HasSubstr("\ntessera_pipes{state=\"busy\"} 1\n"));
    EXPECT_THAT(response.body, HasSubstr("\ntessera_pipes{state=\"free\"} 0\n"));
    EXPECT_THAT(response.body, HasSubstr("\ntessera_http_requests_total{code=\"404\"} 2\n"));
    EXPECT_THAT(response.body, HasSubstr("# TYPE tessera_frame_seconds gauge\n"));
}

TEST(HttpRoutes, SilentControlLoopIsUnavailable) {
    SilentRoutes silent(milliseconds(200));
    Routes& routes = silent.routes;
    const auto response = routes.handle({"GET", "/healthz", "", ""}, {});
    EXPECT_EQ(response.status, 503);
    EXPECT_EQ(json::parse(response.body)["code"], "unavailable");
    routes.shutdown();
    EXPECT_EQ(routes.handle({"GET", "/v1/nodes", "", "Bearer " + admin_token}, {}).status, 503);
}

TEST(HttpRoutes, ConnectTimeoutBoundsTheWaitAndSaysTheDeadlinePassed) {
    // Far longer than the caller's bound below: only that one can end it.
    SilentRoutes silent(milliseconds(20000));
    Routes& routes = silent.routes;
    HttpRequest request{"POST", "/tessera.v1.Nodes/ListNodes", "{}", "Bearer " + admin_token};
    request.connect_timeout_ms = "150";
    const auto asked = std::chrono::steady_clock::now();
    const auto response = routes.handle(request, {});
    EXPECT_LT(std::chrono::steady_clock::now() - asked, milliseconds(10000));
    EXPECT_EQ(response.status, 504) << response.body;
    EXPECT_EQ(json::parse(response.body)["code"], "deadline_exceeded");
    EXPECT_THAT(json::parse(response.body).value("message", ""),
                StartsWith("the caller's deadline, 150 ms: no answer within it"));
    for (const char* bad : {"0", "-5", "12345678901", "1.5", "soon"}) {
        request.connect_timeout_ms = bad;
        const auto refused = routes.handle(request, {});
        EXPECT_EQ(refused.status, 400) << bad;
        EXPECT_THAT(refused.body, HasSubstr("Connect-Timeout-Ms")) << bad;
    }
    routes.shutdown();
}

}  // namespace
}  // namespace tessera::server
