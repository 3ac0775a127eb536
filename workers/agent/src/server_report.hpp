// A render client's link to the server's report inbox: the local one, with
// ZMQ PLAIN, where the server is of this host and user (final images' planes
// then in shared memory), CurveZMQ over TCP otherwise. What goes on it: a
// frame's final images and its report. Used from the frame thread, and
// lend() from the pipe threads too: its mutex owns the pool.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "tessera/render/task_statistics.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/shared_memory.hpp"
#include "tessera/v1/session.pb.h"

namespace tessera::agent {

class ServerReport {
public:
    // `make_pool` is asked for the final images' pool where the link is
    // local; it may give none, and planes then go through the socket.
    ServerReport(zmq::context_t& context, const transport::CurveKeys& keys,
                 const v1::StartSession& start,
                 const std::function<std::unique_ptr<transport::SharedMemoryPool>()>& make_pool);

    // The socket's endpoint, for the log.
    std::string endpoint() const;

    // Sends a destination's final image, `part` as encode_frame made it.
    // Throws what transport::send throws.
    void final_image(int destination, v1::Eye eye, transport::FrameMessage part);
    void report(const v1::FrameReport& summary);

    // Shared memory to take a final image of `bytes` into, which
    // final_image() then sends without a copy; nothing where the link is
    // not local or the pool has no room.
    std::optional<transport::SharedMemoryPool::Loan> lend(std::size_t bytes);

private:
    zmq::socket_t socket_;
    std::mutex pool_mutex_;  // owns pool_
    std::unique_ptr<transport::SharedMemoryPool> pool_;
};

// Adds each task's statistics to `summary`, numbered per channel in plan
// order, as each channel's tasks ran.
void add_tasks(v1::FrameReport& summary, const std::vector<render::TaskStatistics>& statistics);

}  // namespace tessera::agent
