// The ZeroMQ authentication handler (ZAP, RFC 27) of one context: which
// CURVE client keys may connect to the CURVE server sockets of each domain,
// which PLAIN user names and passwords to its PLAIN server sockets (local
// links, local_link.hpp), and the user id each connection's messages then
// carry ("User-Id"), so that a receiver knows who sent a message, not only
// that it was sent.
//
// Owner: whoever owns the context; allow() and forget() may be called from
// any thread, the handler's own thread answers the handshakes. It must be
// made before the first CURVE server socket of its context binds: without
// a handler, libzmq would let every client key in.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <zmq.hpp>

namespace tessera::transport {

class ZapHandler {
public:
    // Binds inproc://zeromq.zap.01 on `context` and starts answering.
    explicit ZapHandler(zmq::context_t& context);
    // Stops answering; the context's CURVE servers must be closed first.
    ~ZapHandler();
    ZapHandler(const ZapHandler&) = delete;
    ZapHandler& operator=(const ZapHandler&) = delete;

    zmq::context_t& context() { return context_; }

    // Clients whose public key (Z85) is `public_key` may connect to the
    // sockets of `domain`, their messages from `user_id`.
    void allow(const std::string& domain, const std::string& public_key,
               const std::string& user_id);
    void forget(const std::string& domain, const std::string& public_key);
    // PLAIN clients that give `user` and `password` may connect to the
    // sockets of `domain`, their messages from `user_id`. forget(domain,
    // user) takes them back.
    void allow_plain(const std::string& domain, const std::string& user,
                     const std::string& password, const std::string& user_id);
    void forget_domain(const std::string& domain);
    // Handshakes refused so far: keys or passwords nobody allowed, domains
    // unknown.
    std::uint64_t refused() const { return refused_.load(); }

private:
    void serve();
    std::string user_of(const std::string& domain, const std::string& public_key) const;
    std::string plain_user_of(const std::string& domain, const std::string& user,
                              const std::string& password) const;

    zmq::context_t& context_;
    zmq::socket_t handler_;
    mutable std::mutex mutex_;
    std::map<std::string, std::map<std::string, std::string>> allowed_;  // domain → key → user
    struct PlainUser {
        std::string password;
        std::string user_id;
    };
    std::map<std::string, std::map<std::string, PlainUser>> plain_;  // domain → user name → …
    std::atomic<std::uint64_t> refused_{0};
    std::atomic<bool> stopping_{false};
    std::thread thread_;
};

}  // namespace tessera::transport
