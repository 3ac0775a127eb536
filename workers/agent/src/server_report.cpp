#include "server_report.hpp"

#include <map>

#include "peer_outbox.hpp"
#include "tessera/core/frame_plan_json.hpp"
#include "tessera/transport/local_link.hpp"
#include "tessera/transport/message.hpp"

namespace tessera::agent {

ServerReport::ServerReport(
    zmq::context_t& context, const transport::CurveKeys& keys, const v1::StartSession& start,
    const std::function<std::unique_ptr<transport::SharedMemoryPool>()>& make_pool)
    : socket_(context, zmq::socket_type::push) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.set(zmq::sockopt::sndtimeo, send_timeout_ms);
    const std::string& local = start.local_report_endpoint();
    if (transport::locally_reachable(local, start.server_host())) {
        transport::make_plain_client(socket_, keys.public_key,
                                     transport::local_password(keys.secret_key));
        socket_.connect(local);
        pool_ = make_pool();
    } else {
        transport::make_curve_client(socket_, keys, start.server_public_key());
        socket_.connect(start.report_endpoint());
    }
}

std::string ServerReport::endpoint() const { return socket_.get(zmq::sockopt::last_endpoint); }

void ServerReport::final_image(int destination, v1::Eye eye, transport::FrameMessage part) {
    v1::FinalImage header;
    header.set_destination(destination);
    header.set_eye(eye);
    {
        std::lock_guard lock(pool_mutex_);
        if (pool_) part = pool_->place(part, 1);
    }
    *header.mutable_frame() = part.header;
    try {
        transport::send(socket_, transport::Message<v1::FinalImage>{
                                     std::move(header), std::move(part.payloads), {}});
    } catch (...) {
        std::lock_guard lock(pool_mutex_);
        if (pool_) pool_->release(part);  // the server never saw it
        throw;
    }
}

std::optional<transport::SharedMemoryPool::Loan> ServerReport::lend(std::size_t bytes) {
    std::lock_guard lock(pool_mutex_);
    if (!pool_) return std::nullopt;
    return pool_->lend(bytes);
}

void ServerReport::report(const v1::FrameReport& summary) {
    transport::send(socket_, transport::Message<v1::FrameReport>{summary, {}, {}});
}

void add_tasks(v1::FrameReport& summary, const std::vector<render::TaskStatistics>& statistics) {
    std::map<std::string, std::uint32_t> next_task;
    for (const auto& s : statistics) {
        auto* t = summary.add_tasks();
        t->set_channel(s.channel);
        t->set_task(next_task[s.channel]++);
        t->set_compound(s.compound);
        t->set_kind(core::task_name(s.kind));
        t->set_seconds(s.seconds);
        t->set_compress_seconds(s.compress_seconds);
        t->set_bytes_sent(s.bytes_sent);
        t->set_wait_seconds(s.wait_seconds);
        t->set_unchanged(s.unchanged);
    }
}

}  // namespace tessera::agent
