#include "tessera/transport/zmq_communicator.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "tessera/composite/tile_assembly.hpp"
#include "tessera/v1/frame_transfer.pb.h"

namespace tessera::transport {

namespace {

using Clock = std::chrono::steady_clock;

int milliseconds(std::chrono::milliseconds duration) { return static_cast<int>(duration.count()); }

}  // namespace

ZmqCommunicator::ZmqCommunicator(zmq::context_t& context, int rank, int size,
                                 const std::string& bind, ZmqCommunicatorOptions options)
    : context_(context),
      rank_(rank),
      size_(size),
      options_(std::move(options)),
      inbox_(context, zmq::socket_type::pull) {
    if (size < 1 || rank < 0 || rank >= size) {
        throw std::invalid_argument("ZmqCommunicator: rank " + std::to_string(rank) + " of size " +
                                    std::to_string(size) + ", expected 0 <= rank < size");
    }
    if (options_.timeout.count() <= 0 || options_.timeout > std::chrono::hours(1)) {
        throw std::invalid_argument("ZmqCommunicator: timeout of " +
                                    std::to_string(options_.timeout.count()) +
                                    " ms, expected 1 ms to 1 hour");
    }
    // Bad codec settings fail here, not at the first send of a frame.
    composite::make_codec(options_.color);
    composite::make_codec(options_.depth);
    // Images still queued for this rank when it closes have no reader.
    inbox_.set(zmq::sockopt::linger, 0);
    inbox_.bind(bind);
    endpoint_ = inbox_.get(zmq::sockopt::last_endpoint);
}

void ZmqCommunicator::connect(const std::vector<std::string>& endpoints) {
    if (endpoints.size() != static_cast<std::size_t>(size_)) {
        throw std::invalid_argument(
            "ZmqCommunicator::connect: " + std::to_string(endpoints.size()) +
            " endpoints, expected " + std::to_string(size_) + ", one per rank");
    }
    peers_.clear();
    for (int peer = 0; peer < size_; ++peer) {
        zmq::socket_t& socket = peers_.emplace_back();
        if (peer == rank_) continue;
        socket = zmq::socket_t(context_, zmq::socket_type::push);
        socket.set(zmq::sockopt::sndtimeo, milliseconds(options_.timeout));
        // Closing waits, up to the timeout, for sent images to leave: a
        // rank that has sent its last band may return at once.
        socket.set(zmq::sockopt::linger, milliseconds(options_.timeout));
        socket.connect(endpoints[static_cast<std::size_t>(peer)]);
    }
}

void ZmqCommunicator::check_peer(int peer, const char* what) const {
    if (peer < 0 || peer >= size_ || peer == rank_) {
        throw std::invalid_argument(std::string(what) + " on rank " + std::to_string(rank_) +
                                    ": peer " + std::to_string(peer) +
                                    " is not another rank of 0.." + std::to_string(size_ - 1));
    }
}

void ZmqCommunicator::send(int to, int tag, composite::Image image) {
    check_peer(to, "send");
    if (peers_.empty()) {
        throw std::logic_error("send on rank " + std::to_string(rank_) + ": not connected");
    }
    FrameMessage frame = encode_frame(image, options_.color, options_.depth);
    Message<v1::CompositeTransfer> message;
    message.header.set_from_rank(rank_);
    message.header.set_tag(tag);
    *message.header.mutable_frame() = std::move(frame.header);
    message.payloads = std::move(frame.payloads);
    transport::send(peers_[static_cast<std::size_t>(to)], std::move(message));
}

void ZmqCommunicator::lend(int to, int tag, const composite::Image& image,
                           const composite::PixelViewport& region) {
    send(to, tag, composite::extract_tile(image, region));
}

void ZmqCommunicator::wait_returned(const composite::Image& /*image*/) {}

void ZmqCommunicator::take_one() {
    try {
        auto message = transport::receive<v1::CompositeTransfer>(inbox_, options_.limits);
        const int from = message.header.from_rank();
        if (from < 0 || from >= size_ || from == rank_) {
            throw TransportError("receive on rank " + std::to_string(rank_) + ": sender rank " +
                                 std::to_string(from) + ", expected another rank of 0.." +
                                 std::to_string(size_ - 1));
        }
        const FrameMessage frame{std::move(*message.header.mutable_frame()),
                                 std::move(message.payloads)};
        arrived_[{from, message.header.tag()}].push_back(decode_frame(frame, options_.expected));
    } catch (const TransportError& e) {
        ++refused_;
        last_refusal_ = e.what();
        spdlog::warn("rank {} refused a message: {}", rank_, e.what());
    }
}

std::shared_ptr<const composite::Image> ZmqCommunicator::receive(int from, int tag) {
    check_peer(from, "receive");
    const auto deadline = Clock::now() + options_.timeout;
    for (;;) {
        const auto box = arrived_.find({from, tag});
        if (box != arrived_.end() && !box->second.empty()) {
            auto image = std::make_shared<const composite::Image>(std::move(box->second.front()));
            box->second.pop_front();
            return image;
        }
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
        zmq::pollitem_t item{inbox_.handle(), 0, ZMQ_POLLIN, 0};
        if (left.count() <= 0 || zmq::poll(&item, 1, left) == 0) {
            throw TransportError(
                "receive on rank " + std::to_string(rank_) + ": no image from rank " +
                std::to_string(from) + " with tag " + std::to_string(tag) + " within " +
                std::to_string(options_.timeout.count()) + " ms" +
                (refused_ == 0 ? std::string()
                               : "; " + std::to_string(refused_) +
                                     " messages refused, the last: " + last_refusal_));
        }
        take_one();
    }
}

}  // namespace tessera::transport
