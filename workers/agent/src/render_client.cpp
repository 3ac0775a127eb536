#include "tessera/agent/render_client.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <zmq.hpp>

#include "client_inbox.hpp"
#include "frame_table.hpp"
#include "peer_outbox.hpp"
#include "server_report.hpp"
#include "tessera/core/frame_plan_json.hpp"
#include "tessera/core/frame_plan_proto.hpp"
#include "tessera/render/pipeline.hpp"
#include "tessera/render/scene.hpp"
#include "tessera/render/scene_data.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/transport/frame_transfer.hpp"
#include "tessera/transport/shared_memory.hpp"
#include "tessera/transport/zap_handler.hpp"

namespace tessera::agent {
namespace v1 = tessera::v1;

namespace {

using Clock = std::chrono::steady_clock;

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

}  // namespace

struct RenderClient::Impl {
    RenderClientOptions options;
    std::string session;
    zmq::context_t context{1};
    // Who may send to the inboxes: the session's peers and the server's
    // task sender, by the keys the server gave; made before they bind.
    transport::ZapHandler zap{context};
    transport::CurveKeys keys;
    std::string host = transport::host_identity();
    composite::CodecSpec color_codec;
    // Of frames read back in floats (blended slabs): the session's color
    // codec where it takes them, else lz4.
    composite::CodecSpec float_color_codec;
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

    FrameTable frames;
    std::unique_ptr<ClientInbox> inbox;

    // Output frames (producer channel, readback task) whose last frame went
    // as its active pixels alone: the encoding copied those out, so shared
    // memory read into for them would be held for nothing. Written and read
    // by the pipe threads.
    std::mutex went_active_mutex;  // owns went_active
    std::set<std::pair<std::string, std::size_t>> went_active;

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
        float_color_codec = color_codec;
        if (!composite::make_codec(color_codec)->accepts(composite::PlaneFormat::rgba16f)) {
            float_color_codec = {composite::CodecKind::lz4};
            spdlog::info(
                "session {}: {} takes rgba8 only; frames read back in floats, which "
                "blend, go as {}",
                session, composite::to_string(color_codec),
                composite::to_string(float_color_codec));
        }
        if (options.start.max_message_bytes() == 0) {
            throw std::invalid_argument("render client of session " + session +
                                        ": start message without max_message_bytes");
        }
        keys = {options.start.client_public_key(), options.start.client_secret_key()};
        inbox = std::make_unique<ClientInbox>(context, zap, keys, options.start,
                                              options.advertise_host, host, frames,
                                              [this](Event event) { post(std::move(event)); });
        std::set<std::string> own{inbox->endpoint()};
        if (!inbox->local_endpoint().empty()) own.insert(inbox->local_endpoint());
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

    void fail(const std::string& reason) {
        {
            std::lock_guard lock(state_mutex);
            if (state_ == State::failed) return;
            state_ = State::failed;
            failure_ = reason;
        }
        spdlog::error("session {}: {}", session, reason);
    }

    void post(Event event) {
        {
            std::lock_guard lock(events_mutex);
            events.push_back(std::move(event));
        }
        events_changed.notify_all();
    }

    void receive_loop() { inbox->run(stopping); }

    void frame_loop() {
        std::shared_ptr<const render::SceneData> scene;
        std::unique_ptr<render::Pipeline> pipeline;
        try {
            const auto& start = options.start;
            render::Scene parsed = render::parse_scene(start.scene_json(), start.scene_name(),
                                                       start.scene_directory());
            const auto& interactive = start.interactive();
            scene = std::make_shared<const render::SceneData>(
                std::move(parsed), interactive.lod() > 0 ? interactive.lod() : 1);
            render::InteractiveQuality quality;
            if (interactive.sample_distance_scale() > 0) {
                quality.sample_distance_scale = interactive.sample_distance_scale();
            }
            quality.effects = interactive.effects();
            // The server shows color only: destination depth is never read.
            pipeline = std::make_unique<render::Pipeline>(
                scene, render::parse_backend(options.backend), false, quality);
        } catch (const std::exception& e) {
            fail(std::string("cannot load the scene: ") + e.what());
            return;
        }
        {
            std::lock_guard lock(state_mutex);
            if (state_ == State::starting) state_ = State::ready;
        }
        spdlog::info(
            "session {}: scene {} loaded ({} triangles, {} while moving, {} voxels); "
            "inbox {}{}",
            session, scene->scene().name, scene->triangles(), scene->coarse_triangles(),
            scene->voxels(), inbox->endpoint(),
            inbox->local_endpoint().empty() ? std::string()
                                            : ", local inbox " + inbox->local_endpoint());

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
        const bool floats = image->color_format == composite::ColorFormat::rgba16f ||
                            image->color_format == composite::ColorFormat::rgba32f;
        auto message = transport::encode_frame(image, floats ? float_color_codec : color_codec,
                                               depth_codec, label, transport::Layout::active);
        stats.compress_seconds = seconds_since(start);
        {
            std::lock_guard lock(went_active_mutex);
            const std::pair<std::string, std::size_t> output{producer.channel, task};
            if (transport::carries_active_pixels(message)) {
                went_active.insert(output);
            } else {
                went_active.erase(output);
            }
        }
        stats.bytes_sent += outbox->send(endpoints, std::move(message));
    }

    // Shared memory to read an output frame into where it goes, raw, to a
    // peer of this host: the peer composites the pixels where the readback
    // put them, with no copy between. Not for an output whose last frame
    // went as its active pixels, which the encoding copies out anyway.
    std::optional<composite::Image> lend_output(const Frame& work,
                                                const core::ChannelPlan& producer, std::size_t task,
                                                const render::ImageShape& shape) {
        const bool raw = color_codec.kind == composite::CodecKind::raw &&
                         (!shape.depth || depth_codec.kind == composite::CodecKind::raw);
        const auto found = work.consumers.find({producer.channel, task});
        if (!raw || found == work.consumers.end()) return std::nullopt;
        {
            std::lock_guard lock(went_active_mutex);
            if (went_active.contains({producer.channel, task})) return std::nullopt;
        }
        const std::set<std::string> endpoints = outbox->endpoints(found->second);
        composite::ImageBuffer<std::uint8_t> color;
        composite::ImageBuffer<float> depth;
        if (shape.color_bytes() > 0) {
            auto loan = outbox->lend(endpoints, shape.color_bytes());
            if (!loan) return std::nullopt;
            color = lent_buffer<std::uint8_t>(std::move(*loan), shape.color_bytes());
        }
        if (shape.depth_values() > 0) {
            auto loan = outbox->lend(endpoints, shape.depth_values() * sizeof(float));
            if (!loan) return std::nullopt;
            depth = lent_buffer<float>(std::move(*loan), shape.depth_values());
        }
        return shape.image(std::move(color), std::move(depth), "shared memory for an output");
    }

    // A loan's bytes as `values` values of T, lent to an image for writing.
    template <typename T>
    static composite::ImageBuffer<T> lent_buffer(transport::SharedMemoryPool::Loan loan,
                                                 std::size_t values) {
        return composite::ImageBuffer<T>::lend(reinterpret_cast<T*>(loan.data), values,
                                               std::move(loan.hold));
    }

    // Shared memory to take a destination's image into where it goes raw
    // (the session's transfer is not lossy) to a server of this host.
    static std::optional<composite::Image> lend_final(ServerReport& report,
                                                      const composite::CodecSpec& color,
                                                      const render::ImageShape& shape) {
        if (color.kind != composite::CodecKind::raw || shape.depth || shape.color_bytes() == 0) {
            return std::nullopt;
        }
        auto loan = report.lend(shape.color_bytes());
        if (!loan) return std::nullopt;
        return shape.image(lent_buffer<std::uint8_t>(std::move(*loan), shape.color_bytes()), {},
                           "shared memory for a final image");
    }

    // The codec of final images: raw unless the session chose lossy
    // transfer. On the way to the server copying costs less than
    // compressing, and the server encodes once for viewers anyway.
    composite::CodecSpec final_color_codec() const {
        return color_codec.kind == composite::CodecKind::jpeg
                   ? color_codec
                   : composite::CodecSpec{composite::CodecKind::raw};
    }

    void run_frame(const std::shared_ptr<const Frame>& shared, render::Pipeline& pipeline,
                   ServerReport& report) {
        const Frame& work = *shared;
        const std::uint64_t frame = work.plan.frame;
        auto state = frames.open(frame);
        v1::FrameReport summary;
        summary.set_session_id(session);
        summary.set_frame(frame);
        summary.set_client(options.agent_name);
        if (!state) {
            summary.set_error("frame " + std::to_string(frame) + " came after a later one");
            report.report(summary);
            return;
        }
        for (auto& message : frames.start(*state, shared)) {
            try {
                inbox->decode(*state, work.plan, std::move(message));
            } catch (const std::exception& e) {
                spdlog::warn("session {}: dropped an input frame: {}", session, e.what());
            }
        }
        try {
            auto result = pipeline.run(
                work.plan, state->exchange,
                [&](const core::ChannelPlan& producer, std::size_t task,
                    const std::shared_ptr<const composite::Image>& image,
                    render::TaskStatistics& stats) {
                    send_output(frame, work, producer, task, image, stats);
                },
                [&](const core::ChannelPlan& channel, std::optional<std::size_t> task,
                    const render::ImageShape& shape) {
                    return task ? lend_output(work, channel, *task, shape)
                                : lend_final(report, final_color_codec(), shape);
                });
            const auto final_start = Clock::now();
            double captured = 0;
            for (auto& shown : result.destinations) {
                captured += shown.seconds;
                // A raw image travels from its own buffer, not a copy, and
                // the buffer goes back to the pipeline once sent.
                report.final_image(
                    shown.destination, eye_message(shown.eye),
                    transport::encode_frame(
                        pipeline.share(std::move(shown.image)), final_color_codec(), depth_codec,
                        {session, frame, "final",
                         work.plan.destinations[std::size_t(shown.destination)].channel,
                         core::eye_name(shown.eye)}));
            }
            summary.set_final_seconds(captured + seconds_since(final_start));
            add_tasks(summary, result.statistics);
        } catch (const std::exception& e) {
            summary.set_error(e.what());
        }
        // A frame given up because this render client stops is no frame
        // that failed: the server asked for the stop, or the agent is gone
        // (killed, its render client sees the end of its pipe before the
        // signal that ends it too) and the server hears of that by the
        // heartbeats; a report of it would fail the session.
        if (stopping.load()) return;
        const Received received = frames.finish(frame);
        summary.set_decompress_seconds(received.decompress_seconds);
        summary.set_bytes_received(received.bytes);
        try {
            report.report(summary);
        } catch (const std::exception& e) {
            fail(std::string("cannot report to the server: ") + e.what());
        }
    }

    void stop(const std::string& reason) {
        stopping.store(true);
        events_changed.notify_all();
        frames.fail_all(reason);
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

const std::string& RenderClient::inbox() const { return impl_->inbox->endpoint(); }

const std::string& RenderClient::local_inbox() const { return impl_->inbox->local_endpoint(); }

const std::string& RenderClient::host() const { return impl_->host; }

}  // namespace tessera::agent
