// A render client's sockets to the inboxes of its session's other render
// clients: which endpoint each channel receives on (the peer's local inbox
// where it is on this host and user, its TCP inbox with CURVE otherwise),
// and one PUSH socket per endpoint. Planes to local inboxes go through
// shared memory where a pool is given (shared_memory.hpp), the header
// alone through the socket. Used from the frame thread (connect) and the
// pipe threads (send); its mutex owns the sockets, the table and the pool.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "tessera/transport/curve.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/shared_memory.hpp"
#include "tessera/v1/session.pb.h"

namespace tessera::agent {

// A peer or the server that takes longer than this to accept a frame is
// gone; the frame fails instead of the pipe thread hanging on it.
inline constexpr int send_timeout_ms = 10000;

class PeerOutbox {
public:
    // `own` are this client's inboxes: channels there need no socket.
    // `pool` may be null: planes to local inboxes then go through them.
    PeerOutbox(zmq::context_t& context, transport::CurveKeys keys, std::string session,
               std::set<std::string> own, std::unique_ptr<transport::SharedMemoryPool> pool);

    // Replaces the table by `peers` and connects to the endpoints not yet
    // connected. Returns what kept a channel from being reached (a TCP
    // inbox without its key), one line each.
    std::vector<std::string> connect(const v1::SessionPeers& peers);

    // The endpoints of `channels` that are not this client's. Throws
    // std::runtime_error for a channel no SessionPeers named.
    std::set<std::string> endpoints(const std::vector<std::string>& channels) const;

    // Sends `message` to every one of `endpoints`; the last takes its
    // parts, the others share their bytes. Returns the bytes sent.
    std::uint64_t send(const std::set<std::string>& endpoints, transport::FrameMessage message);

    // Shared memory to read a plane of `bytes` into when one of `endpoints`
    // is on this host: send() then publishes it without a copy. Nothing
    // without a pool, for peers elsewhere only, or where the pool has no
    // room.
    std::optional<transport::SharedMemoryPool::Loan> lend(const std::set<std::string>& endpoints,
                                                          std::size_t bytes);

private:
    zmq::context_t& context_;
    const transport::CurveKeys keys_;
    const std::string local_password_;  // on peers' local inboxes, derived from keys_
    const std::string session_;
    const std::set<std::string> own_;
    mutable std::mutex mutex_;
    std::map<std::string, zmq::socket_t> sockets_;        // endpoint → PUSH socket
    std::map<std::string, std::string> channel_inboxes_;  // channel → endpoint
    std::set<std::string> local_;                         // endpoints on this host
    std::unique_ptr<transport::SharedMemoryPool> pool_;
};

}  // namespace tessera::agent
