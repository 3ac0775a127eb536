#include "tessera/transport/zap_handler.hpp"

#include <sodium.h>
#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <vector>
#include <zmq_addon.hpp>

namespace tessera::transport {

namespace {

// How often the handler looks up from its socket to see whether it stops.
constexpr std::chrono::milliseconds stop_check{100};

std::string z85_of(const zmq::message_t& key) {
    std::array<char, 41> text{};
    if (key.size() != 32 || !zmq_z85_encode(text.data(), key.data<std::uint8_t>(), 32)) return {};
    return std::string(text.data(), 40);
}

}  // namespace

ZapHandler::ZapHandler(zmq::context_t& context)
    : context_(context), handler_(context, zmq::socket_type::rep) {
    handler_.set(zmq::sockopt::linger, 0);
    handler_.bind("inproc://zeromq.zap.01");
    thread_ = std::thread([this] { serve(); });
}

ZapHandler::~ZapHandler() {
    stopping_.store(true);
    thread_.join();
}

void ZapHandler::allow(const std::string& domain, const std::string& public_key,
                       const std::string& user_id) {
    std::lock_guard lock(mutex_);
    allowed_[domain][public_key] = user_id;
}

void ZapHandler::forget(const std::string& domain, const std::string& public_key) {
    std::lock_guard lock(mutex_);
    if (auto found = allowed_.find(domain); found != allowed_.end())
        found->second.erase(public_key);
    if (auto found = plain_.find(domain); found != plain_.end()) found->second.erase(public_key);
}

void ZapHandler::allow_plain(const std::string& domain, const std::string& user,
                             const std::string& password, const std::string& user_id) {
    std::lock_guard lock(mutex_);
    plain_[domain][user] = {password, user_id};
}

void ZapHandler::forget_domain(const std::string& domain) {
    std::lock_guard lock(mutex_);
    allowed_.erase(domain);
    plain_.erase(domain);
}

std::string ZapHandler::user_of(const std::string& domain, const std::string& public_key) const {
    std::lock_guard lock(mutex_);
    const auto keys = allowed_.find(domain);
    if (keys == allowed_.end()) return {};
    const auto user = keys->second.find(public_key);
    return user == keys->second.end() ? std::string() : user->second;
}

std::string ZapHandler::plain_user_of(const std::string& domain, const std::string& user,
                                      const std::string& password) const {
    std::lock_guard lock(mutex_);
    const auto users = plain_.find(domain);
    if (users == plain_.end()) return {};
    const auto found = users->second.find(user);
    if (found == users->second.end()) return {};
    const std::string& expected = found->second.password;
    // Compared in constant time: how long a refusal takes tells nothing of
    // how much of the password was right.
    if (expected.size() != password.size() ||
        sodium_memcmp(expected.data(), password.data(), expected.size()) != 0) {
        return {};
    }
    return found->second.user_id;
}

void ZapHandler::serve() {
    zmq::pollitem_t items[] = {{handler_.handle(), 0, ZMQ_POLLIN, 0}};
    while (!stopping_.load()) {
        try {
            if (zmq::poll(items, 1, stop_check) == 0) continue;
            // version, request id, domain, address, identity, mechanism,
            // credentials (CURVE: the client's 32-byte public key; PLAIN:
            // user name, password).
            std::vector<zmq::message_t> request;
            if (!zmq::recv_multipart(handler_, std::back_inserter(request))) continue;
            const std::string id = request.size() > 1 ? request[1].to_string() : std::string();
            std::string user;
            if (request.size() == 7 && request[0].to_string_view() == "1.0" &&
                request[5].to_string_view() == "CURVE") {
                user = user_of(request[2].to_string(), z85_of(request[6]));
            } else if (request.size() == 8 && request[0].to_string_view() == "1.0" &&
                       request[5].to_string_view() == "PLAIN") {
                user = plain_user_of(request[2].to_string(), request[6].to_string(),
                                     request[7].to_string());
            }
            const bool ok = !user.empty();
            if (!ok) {
                refused_.fetch_add(1);
                spdlog::debug("zap: refused a client of domain '{}' from {}",
                              request.size() > 2 ? request[2].to_string() : std::string("?"),
                              request.size() > 3 ? request[3].to_string() : std::string("?"));
            }
            std::array<zmq::const_buffer, 6> reply{
                zmq::str_buffer("1.0"),
                zmq::buffer(id),
                zmq::buffer(std::string_view(ok ? "200" : "400")),
                zmq::buffer(std::string_view(ok ? "OK" : "no such key")),
                zmq::buffer(user),
                zmq::str_buffer("")};
            (void)zmq::send_multipart(handler_, reply);
        } catch (const zmq::error_t& e) {
            if (e.num() == ETERM) return;
            spdlog::warn("zap: {}", e.what());
        }
    }
}

}  // namespace tessera::transport
