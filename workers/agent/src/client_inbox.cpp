#include "client_inbox.hpp"

#include <arpa/inet.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <stdexcept>
#include <utility>

#include "tessera/core/frame_plan_json.hpp"
#include "tessera/core/frame_plan_proto.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/message.hpp"

namespace tessera::agent {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds poll_period{100};

// The inboxes' ZAP domains and the users they name their senders.
constexpr const char* inbox_domain = "inbox";
constexpr const char* local_inbox_domain = "inbox-local";
constexpr const char* server_user = "server";
const std::string peer_user_prefix = "peer ";

// Parts of the frames in flight from every peer, and their tasks.
constexpr int receive_high_water_mark = 1024;

// Where the inbox listens: on the address peers are told, not on every
// interface, when that address is one this host can bind (an IP address);
// a host name, as container networks give, is bound on every interface,
// since ZeroMQ binds no names.
std::string inbox_interface(const std::string& advertise_host) {
    std::string host = advertise_host;
    if (host.size() > 2 && host.front() == '[' && host.back() == ']')
        host = host.substr(1, host.size() - 2);
    in6_addr v6{};
    in_addr v4{};
    if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return host;
    if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) return "[" + host + "]";
    spdlog::info("render client inbox: {} is a host name; listening on every interface",
                 advertise_host);
    return "*";
}

}  // namespace

std::string folder_prefix(const std::string& session) {
    std::string prefix;
    for (const char c : session) {
        if (prefix.size() == 32) break;
        if (std::isalnum(static_cast<unsigned char>(c)) || c == '-') prefix += c;
    }
    return prefix.empty() ? std::string("session") : prefix;
}

ClientInbox::ClientInbox(zmq::context_t& context, transport::ZapHandler& zap,
                         const transport::CurveKeys& keys, const v1::StartSession& start,
                         const std::string& advertise_host, const std::string& host,
                         FrameTable& frames, std::function<void(Event)> post)
    : session_(start.session_id()),
      frames_(frames),
      post_(std::move(post)),
      socket_(context, zmq::socket_type::pull),
      local_socket_(context, zmq::socket_type::pull) {
    zap.allow(inbox_domain, start.task_public_key(), server_user);
    for (const auto& [agent_id, key] : start.peer_keys()) {
        zap.allow(inbox_domain, key, peer_user_prefix + agent_id);
    }
    transport::make_curve_server(socket_, keys, inbox_domain);
    socket_.set(zmq::sockopt::linger, 0);
    // A peer that sends more than one frame part of the session's largest
    // window is cut off before its bytes fill memory.
    socket_.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(start.max_message_bytes()));
    socket_.set(zmq::sockopt::rcvhwm, receive_high_water_mark);
    const std::string interface = inbox_interface(advertise_host);
    try {
        socket_.bind("tcp://" + interface + ":*");
    } catch (const zmq::error_t& e) {
        throw std::runtime_error("render client of session " + session_ +
                                 ": cannot bind its inbox on " + interface + ": " + e.what());
    }
    const std::string bound = socket_.get(zmq::sockopt::last_endpoint);
    endpoint_ = "tcp://" + advertise_host + bound.substr(bound.rfind(':'));
    bind_local(start, zap, host);
}

void ClientInbox::bind_local(const v1::StartSession& start, transport::ZapHandler& zap,
                             const std::string& host) {
    if (host.empty()) return;
    try {
        for (const auto& [agent_id, key] : start.peer_keys()) {
            const auto password = start.peer_local_passwords().find(agent_id);
            if (password == start.peer_local_passwords().end()) continue;
            zap.allow_plain(local_inbox_domain, key, password->second, peer_user_prefix + agent_id);
        }
        local_folder_.emplace(folder_prefix(session_));
        local_socket_.set(zmq::sockopt::linger, 0);
        local_socket_.set(zmq::sockopt::maxmsgsize,
                          static_cast<int64_t>(start.max_message_bytes()));
        local_socket_.set(zmq::sockopt::rcvhwm, receive_high_water_mark);
        transport::make_plain_server(local_socket_, local_inbox_domain);
        local_endpoint_ = local_folder_->endpoint("inbox");
        local_socket_.bind(local_endpoint_);
    } catch (const std::exception& e) {
        local_endpoint_.clear();
        spdlog::warn("session {}: peers on this host send over TCP: no local inbox: {}", session_,
                     e.what());
    }
}

void ClientInbox::run(const std::atomic<bool>& stopping) {
    zmq::pollitem_t items[] = {{socket_.handle(), 0, ZMQ_POLLIN, 0},
                               {local_socket_.handle(), 0, ZMQ_POLLIN, 0}};
    // Frames are at most a whole color and depth buffer of a window.
    transport::ReceiveLimits limits;
    limits.max_payloads = transport::max_frame_payloads;
    while (!stopping.load()) {
        try {
            zmq::poll(items, 2, poll_period);
        } catch (const zmq::error_t& e) {
            if (e.num() != EINTR) throw;
            continue;
        }
        for (int i = 0; i < 2; ++i) {
            if (!(items[i].revents & ZMQ_POLLIN)) continue;
            zmq::socket_t& socket = i == 0 ? socket_ : local_socket_;
            try {
                dispatch(transport::receive_any(socket, limits), i == 1);
            } catch (const std::exception& e) {
                spdlog::warn("session {}: inbox dropped a message: {}", session_, e.what());
            }
        }
    }
}

// `local`: it came on the local inbox, which only peers may use.
void ClientInbox::dispatch(transport::AnyMessage message, bool local) {
    // Tasks and peers come from the server, frame parts from peers.
    const bool from_server = message.sender == server_user && !local;
    if (message.is<v1::FramePart>() ? from_server : !from_server) {
        throw std::runtime_error("a " + transport::type_name(message) + " from " +
                                 (message.sender.empty() ? "no one known" : message.sender));
    }
    if (message.is<v1::FrameTasks>()) {
        auto tasks = transport::unpack<v1::FrameTasks>(std::move(message));
        if (tasks.header.session_id() != session_) {
            throw std::runtime_error("tasks of session '" + tasks.header.session_id() + "'");
        }
        auto frame = std::make_shared<Frame>();
        frame->plan = core::from_proto(tasks.header.plan(), &frame->consumers);
        post_(std::shared_ptr<const Frame>(std::move(frame)));
    } else if (message.is<v1::FramePart>()) {
        auto part = transport::unpack<v1::FramePart>(std::move(message));
        // Before any other check: a part refused later still gives its
        // segments back when it goes.
        if (local) {
            shared_memory_.resolve(part);
        } else if (transport::names_shared_memory(part)) {
            throw std::runtime_error("a frame part over TCP that names shared memory");
        }
        receive_frame(std::move(part));
    } else if (message.is<v1::SessionPeers>()) {
        auto peers = transport::unpack<v1::SessionPeers>(std::move(message));
        post_(peers.header);
    } else {
        throw std::runtime_error("a " + transport::type_name(message) +
                                 ", expected FrameTasks, FramePart or SessionPeers");
    }
}

void ClientInbox::receive_frame(transport::FrameMessage part) {
    const auto& header = part.header;
    if (header.session_id() != session_) {
        throw std::runtime_error("frame of session '" + header.session_id() + "'");
    }
    auto state = frames_.open(header.frame_number());
    if (!state) {
        spdlog::debug("session {}: frame {} is done; dropped its late \"{}\" from {}", session_,
                      header.frame_number(), header.output_frame(), header.channel());
        return;
    }
    if (const auto work = frames_.work_or_keep(*state, part)) {
        decode(*state, work->plan, std::move(part));
    }
}

// A raw frame of every pixel is composited where it arrived: the image
// borrows the message; so are the active pixels of a sparse depth frame.
void ClientInbox::decode(FrameState& state, const core::FramePlan& plan,
                         transport::FrameMessage part) {
    const auto message = std::make_shared<const transport::FrameMessage>(std::move(part));
    const auto& header = message->header;
    const core::PlanTask* consumer = nullptr;
    const core::FrameInput* input = nullptr;
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) {
            if (std::string(core::eye_name(task.eye)) != header.eye()) continue;
            for (const auto& in : task.input_frames) {
                if (in.from_channel == header.channel() && in.name == header.output_frame()) {
                    consumer = &task;
                    input = &in;
                }
            }
        }
    }
    if (!input) {
        throw std::runtime_error("frame " + std::to_string(plan.frame) + ": \"" +
                                 header.output_frame() + "\" from " + header.channel() + " (eye " +
                                 header.eye() + ") is no input of this client");
    }
    transport::FrameExpectations expected;
    expected.destination = plan.destinations[std::size_t(consumer->destination)].size;
    expected.color_formats = {input->color_format, composite::ColorFormat::none};
    expected.depth = input->op == core::CompositeOp::depth || header.depth();
    expected.session_id = session_;
    expected.frame_number = plan.frame;
    const auto start = Clock::now();
    std::uint64_t bytes = 0;
    for (const auto& payload : message->payloads) bytes += payload.size();
    auto account = [&] {
        frames_.account(state, std::chrono::duration<double>(Clock::now() - start).count(), bytes);
    };
    if (transport::carries_active_pixels(*message) && input->op == core::CompositeOp::depth) {
        // The depth kernel reads the active pixels as they came.
        auto sparse = std::make_shared<const composite::SparseImage>(
            transport::decode_sparse_frame(message, expected));
        account();
        state.exchange.put(header.channel(), header.output_frame(), consumer->eye,
                           std::move(sparse));
        return;
    }
    const auto& v = header.viewport();
    const std::size_t pixels = std::size_t(std::max(0, v.w())) * std::size_t(std::max(0, v.h()));
    composite::Image image =
        decoded_.take(pixels * composite::bytes_per_pixel(input->color_format),
                      expected.depth ? pixels : 0, {v.x(), v.y(), v.w(), v.h()});
    transport::decode_frame(message, expected, image);
    account();
    state.exchange.put(header.channel(), header.output_frame(), consumer->eye,
                       decoded_.share(std::move(image)));
}

}  // namespace tessera::agent
