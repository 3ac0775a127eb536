#include "frame_watcher.hpp"

#include <fmt/format.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/proto_utils.h>
#include <grpcpp/impl/rpc_method.h>
#include <grpcpp/support/sync_stream.h>

#include <stdexcept>

#include "tessera/v1/service.pb.h"

namespace tessera::bench {

FrameWatcher::FrameWatcher(const std::string& address, const std::string& token,
                           std::string session, std::string format, unsigned quality)
    : session_(std::move(session)),
      format_(std::move(format)),
      quality_(quality),
      context_(std::make_unique<grpc::ClientContext>()) {
    thread_ = std::thread([this, address, token] { watch(address, token); });
}

FrameWatcher::~FrameWatcher() {
    stopping_ = true;
    {
        std::lock_guard lock(mutex_);
        context_->TryCancel();
    }
    thread_.join();
}

std::string FrameWatcher::error() const {
    std::lock_guard lock(mutex_);
    return error_;
}

void FrameWatcher::wait_for_frames(std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (frames_ == 0) {
        if (std::chrono::steady_clock::now() >= deadline) {
            throw std::runtime_error(fmt::format("WatchFrames: no frame within {} ms{}",
                                                 timeout.count(),
                                                 error().empty() ? "" : ": " + error()));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
}

void FrameWatcher::watch(const std::string& address, const std::string& token) {
    const auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
    tessera::v1::WatchFramesRequest request;
    request.set_id(session_);
    request.set_format(format_);
    request.set_quality(quality_);
    // The call of a server stream by its name, as generated stubs make it:
    // the bench speaks bytes and parses them itself.
    const grpc::internal::RpcMethod method("/tessera.v1.Sessions/WatchFrames",
                                           grpc::internal::RpcMethod::SERVER_STREAMING);
    grpc::ClientContext* context = nullptr;
    {
        std::lock_guard lock(mutex_);
        context = context_.get();
        context->AddMetadata("authorization", "Bearer " + token);
    }
    std::unique_ptr<grpc::ClientReader<tessera::v1::WatchFramesResponse>> reader(
        grpc::internal::ClientReaderFactory<tessera::v1::WatchFramesResponse>::Create(
            channel.get(), method, context, request));
    tessera::v1::WatchFramesResponse frame;
    while (reader->Read(&frame)) {
        bytes_ += frame.image().size();
        ++frames_;
    }
    const grpc::Status status = reader->Finish();
    if (!stopping_) {
        std::lock_guard lock(mutex_);
        error_ = fmt::format("the stream ended: {} {}", int(status.error_code()),
                             status.error_message());
    }
}

}  // namespace tessera::bench
