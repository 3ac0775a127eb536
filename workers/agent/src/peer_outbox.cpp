#include "peer_outbox.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <utility>

#include "tessera/transport/local_link.hpp"
#include "tessera/transport/message.hpp"

namespace tessera::agent {

PeerOutbox::PeerOutbox(zmq::context_t& context, transport::CurveKeys keys, std::string session,
                       std::set<std::string> own, std::unique_ptr<transport::SharedMemoryPool> pool)
    : context_(context),
      keys_(std::move(keys)),
      local_password_(transport::local_password(keys_.secret_key)),
      session_(std::move(session)),
      own_(std::move(own)),
      pool_(std::move(pool)) {}

std::vector<std::string> PeerOutbox::connect(const v1::SessionPeers& peers) {
    std::lock_guard lock(mutex_);
    channel_inboxes_.clear();
    local_.clear();
    std::vector<std::string> problems;
    std::size_t local_links = 0;
    std::size_t tcp_links = 0;
    for (const auto& [channel, remote] : peers.channel_inboxes()) {
        // A channel on a peer of this host and user gets that peer's local
        // inbox; any other, its TCP inbox with CURVE.
        const auto local = peers.channel_local_inboxes().find(channel);
        const auto at = peers.channel_hosts().find(channel);
        const bool near = local != peers.channel_local_inboxes().end() &&
                          at != peers.channel_hosts().end() &&
                          (own_.contains(local->second) ||
                           transport::locally_reachable(local->second, at->second));
        const std::string& endpoint = near ? local->second : remote;
        channel_inboxes_[channel] = endpoint;
        if (near) local_.insert(endpoint);
        if (own_.contains(endpoint) || sockets_.contains(endpoint)) continue;
        zmq::socket_t socket{context_, zmq::socket_type::push};
        socket.set(zmq::sockopt::linger, 0);
        socket.set(zmq::sockopt::sndtimeo, send_timeout_ms);
        if (near) {
            transport::make_plain_client(socket, keys_.public_key, local_password_);
        } else {
            const auto key = peers.channel_keys().find(channel);
            if (key == peers.channel_keys().end()) {
                problems.push_back("peers: no key for the inbox of channel '" + channel + "'");
                continue;
            }
            transport::make_curve_client(socket, keys_, key->second);
        }
        socket.connect(endpoint);
        sockets_.emplace(endpoint, std::move(socket));
        ++(near ? local_links : tcp_links);
    }
    spdlog::info("session {}: {} peer inbox(es) through ipc:// on this host, {} over TCP", session_,
                 local_links, tcp_links);
    return problems;
}

std::set<std::string> PeerOutbox::endpoints(const std::vector<std::string>& channels) const {
    std::lock_guard lock(mutex_);
    std::set<std::string> out;
    for (const auto& channel : channels) {
        const auto at = channel_inboxes_.find(channel);
        if (at == channel_inboxes_.end()) {
            throw std::runtime_error("no inbox known for channel " + channel);
        }
        if (!own_.contains(at->second)) out.insert(at->second);
    }
    return out;
}

std::optional<transport::SharedMemoryPool::Loan> PeerOutbox::lend(
    const std::set<std::string>& endpoints, std::size_t bytes) {
    std::lock_guard lock(mutex_);
    if (!pool_) return std::nullopt;
    const bool near = std::any_of(endpoints.begin(), endpoints.end(),
                                  [&](const std::string& e) { return local_.contains(e); });
    if (!near) return std::nullopt;
    return pool_->lend(bytes);
}

std::uint64_t PeerOutbox::send(const std::set<std::string>& endpoints,
                               transport::FrameMessage message) {
    std::uint64_t bytes = 0;
    for (const auto& part : message.payloads) bytes += part.size();
    std::unique_lock lock(mutex_);
    std::vector<std::string> local;
    std::vector<std::string> remote;
    for (const auto& endpoint : endpoints) {
        (pool_ && local_.contains(endpoint) ? local : remote).push_back(endpoint);
    }
    // The planes for peers of this host are copied into shared memory
    // without the lock: pipes of this agent sending at once copy side by
    // side, and only claim their segments and send one after the other.
    std::optional<transport::FrameMessage> shared;
    if (!local.empty()) {
        auto placement = pool_->claim(message);
        lock.unlock();
        shared = transport::SharedMemoryPool::fill(message, std::move(placement),
                                                   std::uint32_t(local.size()));
        lock.lock();
    }
    // Sends `out` to each of `to`: the last takes its parts, the others
    // share their bytes through ZeroMQ's reference-counted copies. `sent`
    // counts the sends that went before one that throws.
    auto send_all = [&](transport::FrameMessage& out, const std::vector<std::string>& to,
                        std::size_t& sent) {
        for (; sent < to.size(); ++sent) {
            transport::FrameMessage one;
            one.header = out.header;
            for (auto& part : out.payloads) {
                if (sent + 1 == to.size()) {
                    one.payloads.push_back(std::move(part));
                } else {
                    one.payloads.emplace_back().copy(part);
                }
            }
            transport::send(sockets_.at(to[sent]), std::move(one));
        }
    };
    if (shared) {
        std::size_t sent = 0;
        try {
            send_all(*shared, local, sent);
        } catch (...) {
            // The receivers from the failed one on never see the segments;
            // release reads the header alone, which the sends leave.
            for (std::size_t i = sent; i < local.size(); ++i) pool_->release(*shared);
            throw;
        }
    }
    std::size_t sent = 0;
    send_all(message, remote, sent);
    return bytes * endpoints.size();
}

}  // namespace tessera::agent
