#include "tessera/agent/render_client.hpp"

#include <arpa/inet.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <variant>
#include <zmq.hpp>

#include "peer_outbox.hpp"
#include "server_report.hpp"
#include "tessera/core/frame_plan_json.hpp"
#include "tessera/core/frame_plan_proto.hpp"
#include "tessera/render/frame_exchange.hpp"
#include "tessera/render/image_pool.hpp"
#include "tessera/render/pipeline.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/local_link.hpp"
#include "tessera/transport/message.hpp"
#include "tessera/transport/shared_memory.hpp"
#include "tessera/transport/zap_handler.hpp"

namespace tessera::agent {
namespace v1 = tessera::v1;

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds poll_period{100};

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

v1::Eye eye_message(core::Eye eye) {
    switch (eye) {
        case core::Eye::left:
            return v1::EYE_LEFT;
        case core::Eye::right:
            return v1::EYE_RIGHT;
        case core::Eye::cyclop:
            break;
    }
    return v1::EYE_CYCLOP;
}

// What the frame thread works on, in arrival order.
struct Frame {
    core::FramePlan plan;
    core::Consumers consumers;
};
using Event = std::variant<v1::SessionPeers, std::shared_ptr<const Frame>>;

// One frame's exchange and what receiving its input frames cost.
struct FrameState {
    render::FrameExchange exchange;
    double decompress_seconds = 0;  // guarded by Frames::mutex
    std::uint64_t bytes_received = 0;
    // Frames from peers that came before this client had the frame's tasks.
    std::vector<transport::FrameMessage> early;
    std::shared_ptr<const Frame> work;  // set once the frame thread has it
};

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

// The inboxes' ZAP domains and the users they name their senders.
constexpr const char* inbox_domain = "inbox";
constexpr const char* local_inbox_domain = "inbox-local";
constexpr const char* server_user = "server";
const std::string peer_user_prefix = "peer ";

// A session id as a folder name: the characters LocalFolder takes, at most
// 32 of them, so that the ipc path stays within a socket address's 108
// bytes.
std::string folder_prefix(const std::string& session) {
    std::string prefix;
    for (const char c : session) {
        if (prefix.size() == 32) break;
        if (std::isalnum(static_cast<unsigned char>(c)) || c == '-') prefix += c;
    }
    return prefix.empty() ? std::string("session") : prefix;
}

}  // namespace

struct RenderClient::Impl {
    RenderClientOptions options;
    std::string session;
    zmq::context_t context{1};
    // Who may send to the inbox: the session's peers and the server's task
    // sender, by the keys the server gave; made before the inbox binds.
    transport::ZapHandler zap{context};
    transport::CurveKeys keys;
    zmq::socket_t inbox_socket{context, zmq::socket_type::pull};
    std::string inbox;
    // Frame parts from peers of this host and user, without CURVE; unbound
    // where no private folder could be made.
    std::string host = transport::host_identity();
    std::optional<transport::LocalFolder> local_folder;
    zmq::socket_t local_inbox_socket{context, zmq::socket_type::pull};
    std::string local_inbox;
    // The segments local peers' planes lie in; the inbox thread's.
    transport::SharedMemoryReader shared_memory;
    composite::CodecSpec color_codec;
    composite::CodecSpec depth_codec;

    mutable std::mutex state_mutex;  // owns state_ and failure_
    State state_ = State::starting;
    std::string failure_;

    std::atomic<bool> stopping{false};
    std::atomic<int> threads_running{2};

    // Events from the inbox thread to the frame thread.
    std::mutex events_mutex;
    std::condition_variable events_changed;
    std::deque<Event> events;

    // Buffers of the frames received from peers: a frame's come back once
    // it is done, for the next frame's.
    render::ImagePool decoded;

    // The frames under way, shared by the inbox and the frame thread.
    std::mutex frames_mutex;
    std::map<std::uint64_t, std::shared_ptr<FrameState>> frames;
    std::uint64_t finished_below = 0;  // frames below this are done: late parts are dropped

    // The sockets to peers, used from the pipe threads; made once the
    // inboxes are bound, whose endpoints it needs.
    std::unique_ptr<PeerOutbox> outbox;

    std::thread inbox_thread;
    std::thread frame_thread;

    explicit Impl(RenderClientOptions o) : options(std::move(o)) {
        session = options.start.session_id();
        color_codec = composite::parse_codec_spec(
            options.start.color_codec().empty() ? "lz4" : options.start.color_codec());
        depth_codec = composite::parse_codec_spec(
            options.start.depth_codec().empty() ? "raw" : options.start.depth_codec());
        if (options.start.max_message_bytes() == 0) {
            throw std::invalid_argument("render client of session " + session +
                                        ": start message without max_message_bytes");
        }
        keys = {options.start.client_public_key(), options.start.client_secret_key()};
        zap.allow(inbox_domain, options.start.task_public_key(), server_user);
        for (const auto& [agent_id, key] : options.start.peer_keys()) {
            zap.allow(inbox_domain, key, peer_user_prefix + agent_id);
        }
        transport::make_curve_server(inbox_socket, keys, inbox_domain);
        inbox_socket.set(zmq::sockopt::linger, 0);
        // A peer that sends more than one frame part of the session's
        // largest window is cut off before its bytes fill memory.
        inbox_socket.set(zmq::sockopt::maxmsgsize,
                         static_cast<int64_t>(options.start.max_message_bytes()));
        // Parts of the frames in flight from every peer, and their tasks.
        inbox_socket.set(zmq::sockopt::rcvhwm, 1024);
        const std::string interface = inbox_interface(options.advertise_host);
        try {
            inbox_socket.bind("tcp://" + interface + ":*");
        } catch (const zmq::error_t& e) {
            throw std::runtime_error("render client of session " + session +
                                     ": cannot bind its inbox on " + interface + ": " + e.what());
        }
        const std::string bound = inbox_socket.get(zmq::sockopt::last_endpoint);
        inbox = "tcp://" + options.advertise_host + bound.substr(bound.rfind(':'));
        bind_local_inbox();
        std::set<std::string> own{inbox};
        if (!local_inbox.empty()) own.insert(local_inbox);
        outbox = std::make_unique<PeerOutbox>(context, keys, session, std::move(own),
                                              shared_memory_pool("peers", "peers on this host"));
    }

    // Where this client's planes to peers of this host go; none where no
    // peer can be of this host, or the memory file system refuses.
    // `name` is in the folder's name, `to` says for whom in the log.
    std::unique_ptr<transport::SharedMemoryPool> shared_memory_pool(const std::string& name,
                                                                    const std::string& to) const {
        if (host.empty()) return nullptr;
        try {
            auto pool = std::make_unique<transport::SharedMemoryPool>(
                folder_prefix(session) + "-" + name, transport::SharedMemoryLimits{},
                options.shared_memory);
            spdlog::info("session {}: planes to {} go through shared memory in {}", session, to,
                         pool->folder());
            return pool;
        } catch (const std::exception& e) {
            spdlog::warn("session {}: planes to {} go through ipc:// sockets: {}", session, to,
                         e.what());
            return nullptr;
        }
    }

    void bind_local_inbox() {
        if (host.empty()) return;
        try {
            for (const auto& [agent_id, key] : options.start.peer_keys()) {
                const auto password = options.start.peer_local_passwords().find(agent_id);
                if (password == options.start.peer_local_passwords().end()) continue;
                zap.allow_plain(local_inbox_domain, key, password->second,
                                peer_user_prefix + agent_id);
            }
            local_folder.emplace(folder_prefix(session));
            local_inbox_socket.set(zmq::sockopt::linger, 0);
            local_inbox_socket.set(zmq::sockopt::maxmsgsize,
                                   static_cast<int64_t>(options.start.max_message_bytes()));
            local_inbox_socket.set(zmq::sockopt::rcvhwm, 1024);
            transport::make_plain_server(local_inbox_socket, local_inbox_domain);
            local_inbox = local_folder->endpoint("inbox");
            local_inbox_socket.bind(local_inbox);
        } catch (const std::exception& e) {
            local_inbox.clear();
            spdlog::warn("session {}: peers on this host send over TCP: no local inbox: {}",
                         session, e.what());
        }
    }

    void fail(const std::string& reason) {
        {
            std::lock_guard lock(state_mutex);
            if (state_ == State::failed) return;
            state_ = State::failed;
            failure_ = reason;
        }
        spdlog::error("session {}: {}", session, reason);
    }

    std::shared_ptr<FrameState> frame_state(std::uint64_t frame) {
        std::lock_guard lock(frames_mutex);
        if (frame < finished_below) return nullptr;
        auto& state = frames[frame];
        if (!state) state = std::make_shared<FrameState>();
        return state;
    }

    void post(Event event) {
        {
            std::lock_guard lock(events_mutex);
            events.push_back(std::move(event));
        }
        events_changed.notify_all();
    }

    // ---- inbox thread ------------------------------------------------------

    void receive_loop() {
        zmq::pollitem_t items[] = {{inbox_socket.handle(), 0, ZMQ_POLLIN, 0},
                                   {local_inbox_socket.handle(), 0, ZMQ_POLLIN, 0}};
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
                zmq::socket_t& socket = i == 0 ? inbox_socket : local_inbox_socket;
                try {
                    dispatch(transport::receive_any(socket, limits), i == 1);
                } catch (const std::exception& e) {
                    spdlog::warn("session {}: inbox dropped a message: {}", session, e.what());
                }
            }
        }
    }

    // `local`: it came on the local inbox, which only peers may use.
    void dispatch(transport::AnyMessage message, bool local) {
        // Tasks and peers come from the server, frame parts from peers.
        const bool from_server = message.sender == server_user && !local;
        if (message.is<v1::FramePart>() ? from_server : !from_server) {
            throw std::runtime_error("a " + transport::type_name(message) + " from " +
                                     (message.sender.empty() ? "no one known" : message.sender));
        }
        if (message.is<v1::FrameTasks>()) {
            auto tasks = transport::unpack<v1::FrameTasks>(std::move(message));
            if (tasks.header.session_id() != session) {
                throw std::runtime_error("tasks of session '" + tasks.header.session_id() + "'");
            }
            auto frame = std::make_shared<Frame>();
            frame->plan = core::from_proto(tasks.header.plan(), &frame->consumers);
            post(std::shared_ptr<const Frame>(std::move(frame)));
        } else if (message.is<v1::FramePart>()) {
            auto part = transport::unpack<v1::FramePart>(std::move(message));
            // Before any other check: a part refused later still gives its
            // segments back when it goes.
            if (local) {
                shared_memory.resolve(part);
            } else if (transport::names_shared_memory(part)) {
                throw std::runtime_error("a frame part over TCP that names shared memory");
            }
            receive_frame(std::move(part));
        } else if (message.is<v1::SessionPeers>()) {
            auto peers = transport::unpack<v1::SessionPeers>(std::move(message));
            post(peers.header);
        } else {
            throw std::runtime_error("a " + transport::type_name(message) +
                                     ", expected FrameTasks, FramePart or SessionPeers");
        }
    }

    void receive_frame(transport::FrameMessage message) {
        const auto& header = message.header;
        if (header.session_id() != session) {
            throw std::runtime_error("frame of session '" + header.session_id() + "'");
        }
        auto state = frame_state(header.frame_number());
        if (!state) {
            spdlog::debug("session {}: frame {} is done; dropped its late \"{}\" from {}", session,
                          header.frame_number(), header.output_frame(), header.channel());
            return;
        }
        std::shared_ptr<const Frame> work;
        {
            std::lock_guard lock(frames_mutex);
            work = state->work;
            if (!work) {
                state->early.push_back(std::move(message));
                return;
            }
        }
        decode_into(*state, work->plan, std::move(message));
    }

    // Decodes a peer's output frame against what this client's tasks expect
    // of it, and hands it to the frame's exchange. A raw frame of every pixel
    // is composited where it arrived: the image borrows the message; so are
    // the active pixels of a sparse depth frame.
    void decode_into(FrameState& state, const core::FramePlan& plan,
                     transport::FrameMessage received) {
        const auto message = std::make_shared<const transport::FrameMessage>(std::move(received));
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
                                     header.output_frame() + "\" from " + header.channel() +
                                     " (eye " + header.eye() + ") is no input of this client");
        }
        transport::FrameExpectations expected;
        expected.destination = plan.destinations[std::size_t(consumer->destination)].size;
        expected.color_formats = {composite::ColorFormat::rgba8, composite::ColorFormat::none};
        expected.depth = input->op == core::CompositeOp::depth || header.depth();
        expected.session_id = session;
        expected.frame_number = plan.frame;
        const auto start = Clock::now();
        std::uint64_t bytes = 0;
        for (const auto& part : message->payloads) bytes += part.size();
        auto account = [&] {
            const double took = seconds_since(start);
            std::lock_guard lock(frames_mutex);
            state.decompress_seconds += took;
            state.bytes_received += bytes;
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
        const std::size_t pixels =
            std::size_t(std::max(0, v.w())) * std::size_t(std::max(0, v.h()));
        composite::Image image = decoded.take(pixels * 4, expected.depth ? pixels : 0);
        transport::decode_frame(message, expected, image);
        account();
        state.exchange.put(header.channel(), header.output_frame(), consumer->eye,
                           decoded.share(std::move(image)));
    }

    // ---- frame thread ------------------------------------------------------

    void frame_loop() {
        std::shared_ptr<const render::SceneData> scene;
        std::unique_ptr<render::Pipeline> pipeline;
        try {
            const auto& start = options.start;
            render::Scene parsed = render::parse_scene(start.scene_json(), start.scene_name(),
                                                       start.scene_directory());
            scene = std::make_shared<const render::SceneData>(std::move(parsed));
            // The server shows color only: destination depth is never read.
            pipeline = std::make_unique<render::Pipeline>(
                scene, render::parse_backend(options.backend), false);
        } catch (const std::exception& e) {
            fail(std::string("cannot load the scene: ") + e.what());
            return;
        }
        {
            std::lock_guard lock(state_mutex);
            if (state_ == State::starting) state_ = State::ready;
        }
        spdlog::info("session {}: scene {} loaded ({} triangles, {} voxels); inbox {}{}", session,
                     scene->scene().name, scene->triangles(), scene->voxels(), inbox,
                     local_inbox.empty() ? std::string() : ", local inbox " + local_inbox);

        // Final images to a server of this host go as frame parts to peers
        // do: their planes in shared memory, the frame thread's own pool.
        ServerReport report(context, keys, options.start,
                            [&] { return shared_memory_pool("final", "the server"); });
        spdlog::info("session {}: reports to {}", session, report.endpoint());

        while (true) {
            Event event;
            {
                std::unique_lock lock(events_mutex);
                events_changed.wait(lock, [&] { return stopping.load() || !events.empty(); });
                if (stopping.load()) return;
                event = std::move(events.front());
                events.pop_front();
            }
            if (auto* peers = std::get_if<v1::SessionPeers>(&event)) {
                for (const auto& problem : outbox->connect(*peers)) fail(problem);
                continue;
            }
            run_frame(std::get<std::shared_ptr<const Frame>>(event), *pipeline, report);
        }
    }

    // Sends an output frame to the consumers that are not on this client.
    void send_output(std::uint64_t frame, const Frame& work, const core::ChannelPlan& producer,
                     std::size_t task, const std::shared_ptr<const composite::Image>& image,
                     render::TaskStatistics& stats) {
        const auto found = work.consumers.find({producer.channel, task});
        if (found == work.consumers.end()) return;
        const std::set<std::string> endpoints = outbox->endpoints(found->second);
        if (endpoints.empty()) return;
        const core::PlanTask& readback = producer.tasks[task];
        const auto start = Clock::now();
        transport::FrameLabel label{session, frame, readback.output_frame, producer.channel,
                                    core::eye_name(readback.eye)};
        // Where most of the frame is background, its active pixels alone.
        auto message = transport::encode_frame(image, color_codec, depth_codec, label,
                                               transport::Layout::active);
        stats.compress_seconds = seconds_since(start);
        stats.bytes_sent += outbox->send(endpoints, std::move(message));
    }

    void run_frame(const std::shared_ptr<const Frame>& shared, render::Pipeline& pipeline,
                   ServerReport& report) {
        const Frame& work = *shared;
        const std::uint64_t frame = work.plan.frame;
        auto state = frame_state(frame);
        v1::FrameReport summary;
        summary.set_session_id(session);
        summary.set_frame(frame);
        summary.set_client(options.agent_name);
        if (!state) {
            summary.set_error("frame " + std::to_string(frame) + " came after a later one");
            report.report(summary);
            return;
        }
        std::vector<transport::FrameMessage> early;
        {
            std::lock_guard lock(frames_mutex);
            state->work = shared;
            early.swap(state->early);
        }
        for (auto& message : early) {
            try {
                decode_into(*state, work.plan, std::move(message));
            } catch (const std::exception& e) {
                spdlog::warn("session {}: dropped an input frame: {}", session, e.what());
            }
        }
        try {
            auto result = pipeline.run(work.plan, state->exchange,
                                       [&](const core::ChannelPlan& producer, std::size_t task,
                                           const std::shared_ptr<const composite::Image>& image,
                                           render::TaskStatistics& stats) {
                                           send_output(frame, work, producer, task, image, stats);
                                       });
            const auto final_start = Clock::now();
            double captured = 0;
            for (auto& shown : result.destinations) {
                captured += shown.seconds;
                // Raw unless the session chose lossy transfer: on the way to
                // the server, copying costs less than compressing, and the
                // server encodes once for viewers anyway.
                const composite::CodecSpec lossless{composite::CodecKind::raw};
                const auto& color =
                    color_codec.kind == composite::CodecKind::jpeg ? color_codec : lossless;
                // A raw image travels from its own buffer, not a copy.
                report.final_image(
                    shown.destination, eye_message(shown.eye),
                    transport::encode_frame(
                        std::make_shared<const composite::Image>(std::move(shown.image)), color,
                        depth_codec,
                        {session, frame, "final",
                         work.plan.destinations[std::size_t(shown.destination)].channel,
                         core::eye_name(shown.eye)}));
            }
            summary.set_final_seconds(captured + seconds_since(final_start));
            add_tasks(summary, result.statistics);
        } catch (const std::exception& e) {
            summary.set_error(e.what());
        }
        {
            std::lock_guard lock(frames_mutex);
            summary.set_decompress_seconds(state->decompress_seconds);
            summary.set_bytes_received(state->bytes_received);
            frames.erase(frames.begin(), frames.upper_bound(frame));
            finished_below = std::max(finished_below, frame + 1);
        }
        try {
            report.report(summary);
        } catch (const std::exception& e) {
            fail(std::string("cannot report to the server: ") + e.what());
        }
    }

    void stop(const std::string& reason) {
        stopping.store(true);
        events_changed.notify_all();
        std::lock_guard lock(frames_mutex);
        for (auto& [frame, state] : frames) state->exchange.fail(reason);
    }
};

RenderClient::RenderClient(RenderClientOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {
    auto run = [this](void (Impl::*loop)()) {
        try {
            (impl_.get()->*loop)();
        } catch (const std::exception& e) {
            impl_->fail(e.what());
        }
        --impl_->threads_running;
    };
    impl_->inbox_thread = std::thread(run, &Impl::receive_loop);
    impl_->frame_thread = std::thread(run, &Impl::frame_loop);
}

RenderClient::~RenderClient() {
    impl_->stop("session " + impl_->session + " stopped");
    impl_->inbox_thread.join();
    impl_->frame_thread.join();
}

void RenderClient::stop(const std::string& reason) { impl_->stop(reason); }

bool RenderClient::stopped() const { return impl_->threads_running.load() == 0; }

RenderClient::State RenderClient::state() const {
    std::lock_guard lock(impl_->state_mutex);
    return impl_->state_;
}

std::string RenderClient::failure() const {
    std::lock_guard lock(impl_->state_mutex);
    return impl_->failure_;
}

const std::string& RenderClient::inbox() const { return impl_->inbox; }

const std::string& RenderClient::local_inbox() const { return impl_->local_inbox; }

const std::string& RenderClient::host() const { return impl_->host; }

}  // namespace tessera::agent
