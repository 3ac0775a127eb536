// The compositing schedules' Communicator over ZeroMQ, so direct send and
// binary swap run unchanged between processes and hosts: every
// participant binds one inbox and connects to every other's, peers are
// addressed by rank through a table of endpoints, and each image travels
// as a FramePart message encoded with the codecs the caller chose.
#pragma once

#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>
#include <zmq.hpp>

#include "tessera/composite/codec.hpp"
#include "tessera/composite/communicator.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/message.hpp"

namespace tessera::transport {

struct ZmqCommunicatorOptions {
    composite::CodecSpec color{composite::CodecKind::lz4};
    composite::CodecSpec depth{composite::CodecKind::depth};
    // What every received image must meet: the composite's viewport, the
    // color formats the schedule sends (binary swap carries rgba8 alpha as
    // rgba16f) and whether it carries depth.
    FrameExpectations expected;
    ReceiveLimits limits;
    // The longest a receive waits for its image, a send for room in the
    // queue, and closing for queued images to leave: a peer that died
    // makes its partners fail after this rather than hang.
    std::chrono::milliseconds timeout{10000};
};

class ZmqCommunicator final : public composite::Communicator {
public:
    // Binds this participant's inbox to `bind` ("tcp://127.0.0.1:*" picks
    // a free port; see endpoint()).
    ZmqCommunicator(zmq::context_t& context, int rank, int size, const std::string& bind,
                    ZmqCommunicatorOptions options);

    // The bound endpoint, with the port ZeroMQ chose.
    const std::string& endpoint() const { return endpoint_; }

    // Connects to every other participant; endpoints[r] is rank r's inbox.
    // Throws std::invalid_argument for a table of the wrong size.
    void connect(const std::vector<std::string>& endpoints);

    int rank() const override { return rank_; }
    int size() const override { return size_; }
    // Throws std::logic_error before connect().
    void send(int to, int tag, composite::Image image) override;
    // Encodes the region at once, so the image is never out on loan.
    void lend(int to, int tag, const composite::Image& image,
              const composite::PixelViewport& region) override;
    // Messages that fail their checks are logged, counted and dropped
    // while waiting; throws TransportError when the image has not come
    // within the timeout, naming the last refused message.
    std::shared_ptr<const composite::Image> receive(int from, int tag) override;
    // Returns at once: see lend.
    void wait_returned(const composite::Image& image) override;

    // Messages refused so far.
    std::size_t refused() const { return refused_; }

private:
    void check_peer(int peer, const char* what) const;
    void take_one();

    zmq::context_t& context_;
    int rank_;
    int size_;
    ZmqCommunicatorOptions options_;
    zmq::socket_t inbox_;
    std::string endpoint_;
    std::vector<zmq::socket_t> peers_;
    // (from, tag) -> images that came before they were asked for.
    std::map<std::pair<int, int>, std::deque<composite::Image>> arrived_;
    std::size_t refused_ = 0;
    std::string last_refusal_;
};

}  // namespace tessera::transport
