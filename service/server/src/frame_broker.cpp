#include "tessera/server/frame_broker.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include "tessera/server/api_error.hpp"

namespace tessera::server {
namespace {

using Clock = std::chrono::steady_clock;

// A frame that is there is answered however late its encoding ends, but
// not after this: far beyond a PNG of the largest window.
constexpr std::chrono::seconds encoding_limit{120};

}  // namespace

FrameBroker::FrameBroker(Options options)
    : options_(options), encoder_(options.encoder_threads, options.max_encodings) {
    watch_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (watch_fd_ < 0) {
        throw std::system_error(errno, std::generic_category(), "frame broker: eventfd");
    }
}

FrameBroker::~FrameBroker() {
    shutdown();
    close(watch_fd_);
}

void FrameBroker::shutdown() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    changed_.notify_all();
}

void FrameBroker::queued(const std::string& session, const std::string& application) {
    std::lock_guard lock(mutex_);
    sessions_[session].application = application;
}

void FrameBroker::started(const std::string& session, const std::string& application) {
    std::lock_guard lock(mutex_);
    auto& entry = sessions_[session];
    entry.application = application;
    entry.started = true;
}

void FrameBroker::publish(const std::string& session, int destination, std::uint64_t frame,
                          std::shared_ptr<const transport::FrameMessage> image, bool interactive) {
    {
        std::lock_guard lock(mutex_);
        const auto found = sessions_.find(session);
        if (found == sessions_.end()) return;
        auto& slot = found->second.latest[destination];
        if (slot && slot->frame >= frame) return;
        slot = std::make_shared<Shown>();
        slot->frame = frame;
        slot->image = std::move(image);
        slot->interactive = interactive;
    }
    changed_.notify_all();
}

void FrameBroker::ended(const std::string& session, const std::string& why) {
    {
        std::lock_guard lock(mutex_);
        const auto found = sessions_.find(session);
        if (found == sessions_.end()) return;
        found->second.ended = why;
    }
    changed_.notify_all();
}

void FrameBroker::forget(const std::string& session) {
    {
        std::lock_guard lock(mutex_);
        sessions_.erase(session);
        const std::string prefix = session + "|";
        for (auto it = watches_.lower_bound(prefix);
             it != watches_.end() && it->first.starts_with(prefix);) {
            it = watches_.erase(it);
        }
    }
    changed_.notify_all();
}

void FrameBroker::watch(Watch watch) {
    {
        std::lock_guard lock(mutex_);
        const std::string key =
            watch.session + "|" + std::to_string(watch.destination) + "|" + watch.format.text();
        watches_[key] = std::move(watch);
    }
    const std::uint64_t one = 1;
    (void)!write(watch_fd_, &one, sizeof one);
}

std::vector<Watch> FrameBroker::take_watches() {
    std::uint64_t count = 0;
    // Reset before taking, so that a word told after the swap wakes the
    // loop again.
    (void)!read(watch_fd_, &count, sizeof count);
    std::vector<Watch> out;
    std::lock_guard lock(mutex_);
    out.reserve(watches_.size());
    for (auto& [key, watch] : watches_) out.push_back(std::move(watch));
    watches_.clear();
    return out;
}

FrameFile FrameBroker::answer(const Shown& shown, const FrameQuery& query, const File& file) {
    const auto& v = shown.image->header.viewport();
    const int scale = query.format.half ? 2 : 1;
    FrameFile out;
    out.session = query.session;
    out.frame = shown.frame;
    out.interactive = shown.interactive;
    out.width = std::uint32_t((v.w() + scale - 1) / scale);
    out.height = std::uint32_t((v.h() + scale - 1) / scale);
    out.format = query.format;
    out.file = file;
    return out;
}

FrameFile FrameBroker::wait(const FrameQuery& query, const Caller& caller,
                            std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    const std::string format = query.format.text();
    // The frame this request takes, once there is one: kept while it is
    // encoded, however many newer ones are published meanwhile.
    std::shared_ptr<Shown> taken;
    std::optional<Clock::time_point> encoding_since;
    std::unique_lock lock(mutex_);
    for (;;) {
        if (stopping_) throw ApiError(ApiCode::unavailable, "the server is stopping");
        const auto found = sessions_.find(query.session);
        if (found == sessions_.end() || !caller.sees(found->second.application)) {
            throw ApiError(ApiCode::not_found, "no session '" + query.session + "'", "id");
        }
        const Entry& entry = found->second;
        if (!taken) {
            const auto latest = entry.latest.find(query.destination);
            if (latest != entry.latest.end() &&
                (!query.after || latest->second->frame > *query.after)) {
                taken = latest->second;
            }
        }
        if (taken) {
            if (const auto file = taken->files.find(format); file != taken->files.end()) {
                return answer(*taken, query, file->second);
            }
            if (const auto error = taken->errors.find(format); error != taken->errors.end()) {
                throw ApiError(ApiCode::invalid_argument,
                               fmt::format("frame {}: {}", taken->frame, error->second));
            }
            if (!taken->encoding.count(format)) {
                const bool queued = encoder_.submit(
                    taken->image, query.format,
                    [this, shown = taken, format, session = query.session](
                        File file, const std::string& error) {
                        if (!file) {
                            spdlog::error("session {}: frame {} made no {} file: {}", session,
                                          shown->frame, format, error);
                        }
                        {
                            std::lock_guard done(mutex_);
                            shown->encoding.erase(format);
                            if (file) {
                                shown->files[format] = std::move(file);
                            } else {
                                shown->errors[format] = error;
                            }
                        }
                        changed_.notify_all();
                    });
                if (!queued) {
                    throw ApiError(ApiCode::unavailable,
                                   fmt::format("{} frames wait to be encoded already, the most "
                                               "this server queues; ask again",
                                               options_.max_encodings));
                }
                taken->encoding.insert(format);
            }
            if (!encoding_since) encoding_since = Clock::now();
            if (Clock::now() - *encoding_since > encoding_limit) {
                throw ApiError(ApiCode::unavailable,
                               fmt::format("frame {}: no {} file after {} s", taken->frame, format,
                                           encoding_limit.count()));
            }
            changed_.wait_until(lock, *encoding_since + encoding_limit);
            continue;
        }
        if (entry.ended) throw ApiError(ApiCode::failed_precondition, *entry.ended);
        if (Clock::now() >= deadline) {
            if (!entry.started) {
                throw ApiError(ApiCode::deadline_exceeded,
                               fmt::format("session {} is queued: no frame within {} ms",
                                           query.session, timeout.count()));
            }
            throw ApiError(
                ApiCode::deadline_exceeded,
                fmt::format("session {}: no frame{} within {} ms", query.session,
                            query.after ? " newer than " + std::to_string(*query.after) : "",
                            timeout.count()));
        }
        changed_.wait_until(lock, deadline);
    }
}

}  // namespace tessera::server
