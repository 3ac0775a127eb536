#include "tessera/server/grpc_server.hpp"

#include <fmt/format.h>
#include <google/protobuf/descriptor.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/rpc_service_method.h>
#include <grpcpp/support/method_handler.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.pb.h"
#include "request_binding.hpp"
#include "tessera/server/api_error.hpp"
#include "tessera/server/http_routes.hpp"
#include "tessera/v1/service.pb.h"

namespace tessera::server {
namespace pb = google::protobuf;

namespace {

std::string bytes_of(const grpc::ByteBuffer& buffer) {
    std::vector<grpc::Slice> slices;
    std::string out;
    if (!buffer.Dump(&slices).ok()) return out;
    out.reserve(buffer.Length());
    for (const auto& slice : slices) {
        out.append(reinterpret_cast<const char*>(slice.begin()), slice.size());
    }
    return out;
}

// The caller's deadline as the time left to it; none when it set none.
std::optional<std::chrono::milliseconds> time_left(const grpc::ServerContext& context) {
    const auto deadline = context.deadline();
    if (deadline == std::chrono::system_clock::time_point::max()) return std::nullopt;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::system_clock::now());
    return std::max(left, std::chrono::milliseconds(1));
}

grpc::ByteBuffer buffer_of(const std::string& bytes) {
    grpc::Slice slice(bytes);
    return grpc::ByteBuffer(&slice, 1);
}

// A call answered by `answer`, given the bearer token of its
// `authorization` metadata: its errors as gRPC statuses, the field at
// fault, where an error names one, in the trailing metadata
// `tessera-field` (as the JSON errors' `field`); its code counted.
grpc::Status serve(grpc::ServerContext& context, ApiCounters& counters,
                   const std::function<void(const std::string& credential)>& answer) {
    try {
        const auto& metadata = context.client_metadata();
        const auto authorization = metadata.find("authorization");
        answer(bearer_token(
            authorization == metadata.end()
                ? std::string()
                : std::string(authorization->second.data(), authorization->second.size())));
        counters.count_grpc("ok");
        return grpc::Status::OK;
    } catch (...) {
        const ApiError error = api_error_of(std::current_exception());
        counters.count_grpc(std::string(code_name(error.code())));
        if (!error.field().empty()) context.AddTrailingMetadata("tessera-field", error.field());
        return {static_cast<grpc::StatusCode>(grpc_number(error.code())), error.what()};
    }
}

// One service of the API as gRPC serves it, its methods those of its
// descriptor: each takes and gives the messages' bytes, so that the caller
// is judged before the message is parsed, and the routes answer.
class DescribedService final : public grpc::Service {
public:
    DescribedService(const pb::ServiceDescriptor& service, const Routes& routes,
                     ApiCounters& counters) {
        using grpc::ByteBuffer;
        using grpc::ServerContext;
        for (int i = 0; i < service.method_count(); ++i) {
            const pb::MethodDescriptor& method = *service.method(i);
            if (method.client_streaming()) {
                throw std::logic_error(method.full_name() + ": client streams are not served");
            }
            const std::string rpc = service.full_name() + "/" + method.name();
            // gRPC keeps the name's pointer.
            const char* path = paths_.emplace_back("/" + rpc).c_str();
            if (method.server_streaming()) {
                AddMethod(new grpc::internal::RpcServiceMethod(
                    path, grpc::internal::RpcMethod::SERVER_STREAMING,
                    new grpc::internal::ServerStreamingHandler<DescribedService, ByteBuffer,
                                                               ByteBuffer>(
                        [&routes, &counters, rpc](DescribedService*, ServerContext* context,
                                                  const ByteBuffer* request,
                                                  grpc::ServerWriter<ByteBuffer>* writer) {
                            const StreamCall call{[writer](const std::string& message) {
                                                      return writer->Write(buffer_of(message));
                                                  },
                                                  [context] { return context->IsCancelled(); }};
                            return serve(*context, counters, [&](const std::string& credential) {
                                routes.server_stream(rpc, credential, bytes_of(*request), call);
                            });
                        },
                        this)));
                continue;
            }
            AddMethod(new grpc::internal::RpcServiceMethod(
                path, grpc::internal::RpcMethod::NORMAL_RPC,
                new grpc::internal::RpcMethodHandler<DescribedService, ByteBuffer, ByteBuffer>(
                    [&routes, &counters, rpc](DescribedService*, ServerContext* context,
                                              const ByteBuffer* request, ByteBuffer* response) {
                        return serve(*context, counters, [&](const std::string& credential) {
                            *response = buffer_of(routes.unary(rpc, credential, time_left(*context),
                                                               bytes_of(*request)));
                        });
                    },
                    this)));
        }
    }

private:
    std::deque<std::string> paths_;
};

}  // namespace

struct GrpcServer::Impl {
    std::string host;
    int port = 0;
    std::vector<std::unique_ptr<DescribedService>> services;
    std::unique_ptr<grpc::Server> server;
    // Asks the routes whether the control loop answers, every health
    // period, and tells the health service; stopped through `stopping`.
    std::thread prober;
    std::mutex mutex;
    std::condition_variable wake;
    bool stopping = false;  // under mutex

    void probe(const Routes& routes, std::chrono::milliseconds period) {
        auto* health = server->GetHealthCheckService();
        std::optional<bool> said;
        std::unique_lock lock(mutex);
        while (!stopping) {
            lock.unlock();
            const bool serving = routes.serving();
            lock.lock();
            if (stopping) break;
            if (serving != said) {
                health->SetServingStatus(serving);
                if (said || !serving) {
                    spdlog::log(serving ? spdlog::level::info : spdlog::level::warn,
                                "grpc: health {}: the control loop {}",
                                serving ? "SERVING" : "NOT_SERVING",
                                serving ? "answers again" : "does not answer");
                }
                said = serving;
            }
            wake.wait_for(lock, period, [this] { return stopping; });
        }
    }
};

GrpcServer::GrpcServer(GrpcServerOptions options, const Routes& routes, ApiCounters& counters)
    : impl_(std::make_unique<Impl>()) {
    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::ServerBuilder builder;
    const std::string where = fmt::format("{}:{}", options.host, options.port);
    builder.AddListeningPort(where, grpc::InsecureServerCredentials(), &impl_->port);
    grpc::ResourceQuota quota("tessera-grpc");
    quota.SetMaxThreads(options.max_threads);
    builder.SetResourceQuota(quota);
    builder.SetMaxReceiveMessageSize(static_cast<int>(options.message_limit));
    builder.AddChannelArgument(GRPC_ARG_MAX_CONCURRENT_STREAMS, options.max_concurrent_streams);
    // gRPC shares a port in use by default (SO_REUSEPORT): a second server
    // would take half of the first one's calls instead of failing.
    builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
    const int idle_ms = static_cast<int>(options.idle_timeout.count());
    builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS, idle_ms);
    builder.AddChannelArgument(GRPC_ARG_SERVER_HANDSHAKE_TIMEOUT_MS, idle_ms);
    // The file that declares the services, by a message it declares (which
    // registers the file with the descriptor pool reflection reads).
    const pb::FileDescriptor& api = *tessera::v1::CreateSessionRequest::descriptor()->file();
    // gRPC serves the health service; its descriptor, linked in here, lets
    // reflection describe it.
    static_cast<void>(grpc::health::v1::HealthCheckRequest::descriptor());
    std::vector<std::string> names;
    for (int i = 0; i < api.service_count(); ++i) {
        const pb::ServiceDescriptor& service = *api.service(i);
        impl_->services.push_back(std::make_unique<DescribedService>(service, routes, counters));
        builder.RegisterService(impl_->services.back().get());
        names.push_back(service.full_name());
    }
    impl_->server = builder.BuildAndStart();
    if (!impl_->server || impl_->port == 0) {
        throw std::runtime_error(fmt::format("grpc: cannot listen on {}", where));
    }
    impl_->host = options.host;
    // Serving once the control loop answers, as /healthz says; every
    // service is the server's, and serves when it does.
    auto* health = impl_->server->GetHealthCheckService();
    health->SetServingStatus("", false);
    for (const auto& name : names) health->SetServingStatus(name, false);
    impl_->prober = std::thread([impl = impl_.get(), &routes, period = options.health_period] {
        impl->probe(routes, period);
    });
    spdlog::debug("grpc: serving {} services on {}", names.size(), address());
}

GrpcServer::~GrpcServer() {
    {
        std::lock_guard lock(impl_->mutex);
        impl_->stopping = true;
    }
    impl_->wake.notify_all();
    impl_->prober.join();
    impl_->server->GetHealthCheckService()->Shutdown();
    impl_->server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(3));
    impl_->server->Wait();
}

unsigned short GrpcServer::port() const { return static_cast<unsigned short>(impl_->port); }

std::string GrpcServer::address() const { return fmt::format("{}:{}", impl_->host, impl_->port); }

}  // namespace tessera::server
