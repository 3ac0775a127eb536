#include "tessera/server/grpc_server.hpp"

#include <gmock/gmock.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <future>
#include <nlohmann/json.hpp>
#include <thread>

#include "grpc/health/v1/health.pb.h"
#include "routes_fixture.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::server {
namespace {

namespace v1 = tessera::v1;
namespace pb = google::protobuf;
using json = nlohmann::json;
using std::chrono::milliseconds;
using test::admin_token;
using test::Serving;
using test::SilentRoutes;
using ::testing::HasSubstr;

// What a call came back with: its status, its response's bytes and the
// trailing metadata.
struct Answer {
    grpc::Status status;
    std::string response;
    std::multimap<std::string, std::string> trailers;
};

// A client of the server's gRPC port that speaks bytes, so that tests can
// send what no generated stub would.
class Client {
public:
    explicit Client(const GrpcServer& server)
        : channel_(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials())),
          stub_(channel_) {}

    Answer call(const std::string& method, const std::string& request,
                const std::string& token = admin_token,
                std::optional<milliseconds> deadline = std::nullopt) {
        grpc::ClientContext context;
        if (!token.empty()) context.AddMetadata("authorization", "Bearer " + token);
        // Far beyond a loopback call; only a hung server reaches it.
        context.set_deadline(std::chrono::system_clock::now() +
                             deadline.value_or(milliseconds(20000)));
        grpc::Slice slice(request);
        const grpc::ByteBuffer sent(&slice, 1);
        grpc::ByteBuffer received;
        std::promise<grpc::Status> done;
        stub_.UnaryCall(&context, method, grpc::StubOptions(), &sent, &received,
                        [&done](grpc::Status status) { done.set_value(std::move(status)); });
        Answer answer{done.get_future().get(), {}, {}};
        std::vector<grpc::Slice> slices;
        if (answer.status.ok() && received.Dump(&slices).ok()) {
            for (const auto& s : slices) {
                answer.response.append(reinterpret_cast<const char*>(s.begin()), s.size());
            }
        }
        for (const auto& [key, value] : context.GetServerTrailingMetadata()) {
            answer.trailers.emplace(std::string(key.data(), key.size()),
                                    std::string(value.data(), value.size()));
        }
        return answer;
    }

    template <typename Response>
    Response call(const std::string& method, const pb::Message& request,
                  const std::string& token = admin_token) {
        const Answer answer = call(method, request.SerializeAsString(), token);
        EXPECT_TRUE(answer.status.ok()) << method << ": " << answer.status.error_message();
        Response response;
        EXPECT_TRUE(response.ParseFromString(answer.response)) << method;
        return response;
    }

private:
    std::shared_ptr<grpc::Channel> channel_;
    grpc::GenericStub stub_;
};

class GrpcServerTest : public ::testing::Test {
protected:
    GrpcServerTest()
        : routes_(test::routes_on(serving_), counters_),
          server_(GrpcServerOptions{}, routes_, counters_) {}

    Serving serving_;
    ApiCounters counters_;
    Routes routes_;
    GrpcServer server_;
    Client client_{server_};
};

TEST_F(GrpcServerTest, ListensWhereItSays) {
    EXPECT_NE(server_.port(), 0);
    EXPECT_EQ(server_.address(), "127.0.0.1:" + std::to_string(server_.port()));
}

TEST_F(GrpcServerTest, AnRpcIsTheRoutesOwnMethod) {
    v1::CreateApplicationRequest create;
    create.set_name("viz-lab");
    const auto made =
        client_.call<v1::Application>("/tessera.v1.Applications/CreateApplication", create);
    EXPECT_EQ(made.name(), "viz-lab");
    ASSERT_FALSE(made.api_key().empty());
    // The HTTP routes see what gRPC made, and the key it gave works there.
    const auto listed =
        routes_.handle({"GET", "/v1/applications", "", "Bearer " + admin_token}, {});
    EXPECT_THAT(listed.body, HasSubstr("viz-lab"));
    EXPECT_EQ(routes_.handle({"GET", "/v1/sessions", "", "Bearer " + made.api_key()}, {}).status,
              200);
    // And the application's key is a caller over gRPC too.
    const auto sessions = client_.call<v1::ListSessionsResponse>(
        "/tessera.v1.Sessions/ListSessions", v1::ListSessionsRequest(), made.api_key());
    EXPECT_EQ(sessions.sessions_size(), 0);
}

TEST_F(GrpcServerTest, EveryRpcOfTheApiIsServed) {
    const pb::FileDescriptor& api = *v1::CreateSessionRequest::descriptor()->file();
    ASSERT_GT(api.service_count(), 0);
    for (int s = 0; s < api.service_count(); ++s) {
        const auto& service = *api.service(s);
        for (int m = 0; m < service.method_count(); ++m) {
            const std::string method = "/" + service.full_name() + "/" + service.method(m)->name();
            // Without a key every method answers, and says who may ask;
            // an rpc gRPC did not know would be UNIMPLEMENTED.
            const auto answer = client_.call(method, "", "");
            EXPECT_EQ(answer.status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << method;
        }
    }
    EXPECT_EQ(client_.call("/tessera.v1.Sessions/NoSuchMethod", "").status.error_code(),
              grpc::StatusCode::UNIMPLEMENTED);
}

TEST_F(GrpcServerTest, TheCallerIsJudgedBeforeTheMessageIsParsed) {
    const std::string garbage = "\xff\xff\xff not protobuf";
    const auto stranger = client_.call("/tessera.v1.Nodes/ListNodes", garbage, "not-a-key");
    EXPECT_EQ(stranger.status.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_THAT(stranger.status.error_message(), ::testing::Not(HasSubstr("protobuf")));
    const auto admin = client_.call("/tessera.v1.Nodes/ListNodes", garbage);
    EXPECT_EQ(admin.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(admin.status.error_message(),
                HasSubstr("not a tessera.v1.ListNodesRequest in binary protobuf"));
}

TEST_F(GrpcServerTest, AnErrorSaysItsCodeAndTheFieldAtFault) {
    v1::GetSessionRequest get;
    get.set_id("s404");
    const auto answer = client_.call("/tessera.v1.Sessions/GetSession", get.SerializeAsString());
    EXPECT_EQ(answer.status.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_THAT(answer.status.error_message(), HasSubstr("s404"));
    ASSERT_EQ(answer.trailers.count("tessera-field"), 1u);
    EXPECT_EQ(answer.trailers.find("tessera-field")->second, "id");
}

TEST_F(GrpcServerTest, MetricsCountEachCallByItsCode) {
    v1::GetSessionRequest get;
    get.set_id("s404");
    for (int i = 0; i < 2; ++i) {
        (void)client_.call("/tessera.v1.Sessions/GetSession", get.SerializeAsString());
    }
    (void)client_.call<v1::ListNodesResponse>("/tessera.v1.Nodes/ListNodes",
                                              v1::ListNodesRequest());
    const auto metrics = routes_.handle({"GET", "/metrics", "", "Bearer " + admin_token}, {});
    EXPECT_THAT(metrics.body, HasSubstr("tessera_grpc_requests_total{code=\"not_found\"} 2\n"));
    EXPECT_THAT(metrics.body, HasSubstr("tessera_grpc_requests_total{code=\"ok\"} 1\n"));
}

// What the health service says of `service` (the health service asks for
// no key: a load balancer's probe has none).
grpc::health::v1::HealthCheckResponse::ServingStatus health_of(Client& client,
                                                               const std::string& service) {
    grpc::health::v1::HealthCheckRequest check;
    check.set_service(service);
    return client
        .call<grpc::health::v1::HealthCheckResponse>("/grpc.health.v1.Health/Check", check, "")
        .status();
}

TEST_F(GrpcServerTest, TheHealthServiceServesTheApisServices) {
    const auto serving = grpc::health::v1::HealthCheckResponse::SERVING;
    // Serving once the first probe found the control loop answering: at
    // once on an idle machine, far within this on a loaded one.
    const auto deadline = std::chrono::steady_clock::now() + milliseconds(10000);
    while (health_of(client_, "") != serving && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(milliseconds(20));
    }
    for (const char* service : {"", "tessera.v1.Sessions", "tessera.v1.Reservations"}) {
        EXPECT_EQ(health_of(client_, service), serving) << service;
    }
    grpc::health::v1::HealthCheckRequest unknown;
    unknown.set_service("tessera.v1.Nothing");
    EXPECT_EQ(client_.call("/grpc.health.v1.Health/Check", unknown.SerializeAsString(), "")
                  .status.error_code(),
              grpc::StatusCode::NOT_FOUND);
}

TEST(GrpcServer, HealthIsNotServingWhileTheControlLoopDoesNotAnswer) {
    SilentRoutes silent(milliseconds(100));
    GrpcServerOptions often;
    often.health_period = milliseconds(50);
    GrpcServer server(often, silent.routes, silent.counters);
    Client client(server);
    // Probe after probe: each waits its 100 ms for the loop and finds none.
    for (int i = 0; i < 10; ++i) {
        EXPECT_EQ(health_of(client, ""), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
        EXPECT_EQ(health_of(client, "tessera.v1.Sessions"),
                  grpc::health::v1::HealthCheckResponse::NOT_SERVING);
        std::this_thread::sleep_for(milliseconds(100));
    }
    silent.routes.shutdown();
}

TEST(GrpcServer, AMessageOverTheLimitIsRefused) {
    Serving serving;
    ApiCounters counters;
    RoutesOptions options;
    options.control = serving.operator_link();
    options.keys = serving.keys();
    Routes routes(options, counters);
    GrpcServerOptions limited;
    limited.message_limit = 1024;
    GrpcServer server(limited, routes, counters);
    Client client(server);
    v1::CreateApplicationRequest create;
    create.set_name(std::string(2048, 'a'));
    const auto answer =
        client.call("/tessera.v1.Applications/CreateApplication", create.SerializeAsString());
    EXPECT_EQ(answer.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    create.set_name("small");
    EXPECT_TRUE(
        client.call("/tessera.v1.Applications/CreateApplication", create.SerializeAsString())
            .status.ok());
}

// Two threads: one polls for calls while the other answers one; a call
// that finds both busy is refused.
GrpcServerOptions two_threads() {
    GrpcServerOptions o;
    o.max_threads = 2;
    return o;
}

TEST(GrpcServer, ACallPastTheThreadsIsRefusedAtOnce) {
    // Far longer than the test: the first call holds its thread throughout.
    SilentRoutes silent(milliseconds(20000));
    GrpcServer server(two_threads(), silent.routes, silent.counters);
    Client client(server);
    auto held = std::async(std::launch::async, [&] {
        return client.call("/tessera.v1.Nodes/ListNodes", "", admin_token, milliseconds(3000));
    });
    // Until the first call is under way: far beyond a loopback call.
    std::this_thread::sleep_for(milliseconds(500));
    const auto asked = std::chrono::steady_clock::now();
    const auto refused = client.call("/tessera.v1.Nodes/ListNodes", "");
    EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
        << refused.status.error_message();
    EXPECT_LT(std::chrono::steady_clock::now() - asked, milliseconds(2000));
    silent.routes.shutdown();
    held.get();
}

TEST(GrpcServer, TheCallersDeadlineBoundsTheWaitOnTheControlLoop) {
    // Far longer than the caller's bound below: only that can end the wait.
    SilentRoutes silent(milliseconds(20000));
    GrpcServer server(two_threads(), silent.routes, silent.counters);
    Client client(server);
    const auto first =
        client.call("/tessera.v1.Nodes/ListNodes", "", admin_token, milliseconds(300));
    EXPECT_EQ(first.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
    // The handler gave up at the caller's deadline and its thread is free
    // again: a handler that waited for the control loop's 20 s would hold
    // it, and the next call would be refused for want of threads.
    std::this_thread::sleep_for(milliseconds(500));
    const auto second =
        client.call("/tessera.v1.Nodes/ListNodes", "", admin_token, milliseconds(300));
    EXPECT_EQ(second.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
        << second.status.error_message();
    silent.routes.shutdown();
}

TEST(GrpcServer, AnAddressInUseIsAnErrorNamingIt) {
    SilentRoutes silent(milliseconds(200));
    GrpcServer first(GrpcServerOptions{}, silent.routes, silent.counters);
    GrpcServerOptions same;
    same.port = first.port();
    try {
        GrpcServer second(same, silent.routes, silent.counters);
        FAIL() << "a second server on port " << first.port();
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(),
                    HasSubstr("grpc: cannot listen on 127.0.0.1:" + std::to_string(first.port())));
    }
    silent.routes.shutdown();
}

}  // namespace
}  // namespace tessera::server
