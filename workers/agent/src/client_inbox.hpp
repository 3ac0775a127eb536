// A render client's inboxes and the thread that reads them: tasks from the
// server, the session's peers from the server, and frame parts from peers,
// over TCP with CurveZMQ, and from peers of this host and user over an
// ipc:// socket with ZMQ PLAIN (transport/local_link.hpp), whose planes lie
// in shared memory. Who may send what is checked before a message is used:
// ZAP names the sender, and only the server sends tasks and peers.
//
// A peer's frame part is decoded against the tasks that consume it and put
// into its frame's exchange; a part that comes before its frame's tasks is
// kept in the frame table until the frame thread has them.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <zmq.hpp>

#include "frame_table.hpp"
#include "tessera/render/image_pool.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/transport/local_link.hpp"
#include "tessera/transport/shared_memory.hpp"
#include "tessera/transport/zap_handler.hpp"
#include "tessera/v1/session.pb.h"

namespace tessera::agent {

// What the inbox hands the frame thread, in arrival order.
using Event = std::variant<v1::SessionPeers, std::shared_ptr<const Frame>>;

// A session id as a folder name: the characters LocalFolder takes, at most
// 32 of them, so that the ipc path stays within a socket address's 108
// bytes.
std::string folder_prefix(const std::string& session);

class ClientInbox {
public:
    // Binds both inboxes, the TCP one on `advertise_host`'s interface; the
    // local one only where `host` (transport::host_identity()) is known
    // and a private folder can be made. Throws std::runtime_error when the
    // TCP inbox cannot be bound.
    ClientInbox(zmq::context_t& context, transport::ZapHandler& zap,
                const transport::CurveKeys& keys, const v1::StartSession& start,
                const std::string& advertise_host, const std::string& host, FrameTable& frames,
                std::function<void(Event)> post);

    // tcp://ADVERTISE_HOST:PORT.
    const std::string& endpoint() const { return endpoint_; }
    // The ipc:// endpoint; empty when there is none.
    const std::string& local_endpoint() const { return local_endpoint_; }

    // The inbox thread: reads until `stopping`. A message refused is
    // logged and dropped; the loop goes on.
    void run(const std::atomic<bool>& stopping);

    // Decodes a peer's output frame against what the frame's tasks expect
    // of it and puts it into the frame's exchange. Called from the inbox
    // thread, and from the frame thread for the parts that came early.
    void decode(FrameState& state, const core::FramePlan& plan, transport::FrameMessage part);

private:
    void bind_local(const v1::StartSession& start, transport::ZapHandler& zap,
                    const std::string& host);
    void dispatch(transport::AnyMessage message, bool local);
    void receive_frame(transport::FrameMessage part);

    std::string session_;
    FrameTable& frames_;
    std::function<void(Event)> post_;
    zmq::socket_t socket_;
    std::string endpoint_;
    std::optional<transport::LocalFolder> local_folder_;
    zmq::socket_t local_socket_;
    std::string local_endpoint_;
    // The segments local peers' planes lie in; the inbox thread's.
    transport::SharedMemoryReader shared_memory_;
    // Buffers of the frames received from peers: a frame's come back once
    // it is done, for the next frame's.
    render::ImagePool decoded_;
};

}  // namespace tessera::agent
