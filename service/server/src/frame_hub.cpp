#include "tessera/server/frame_hub.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "tessera/server/api_error.hpp"

namespace tessera::server {

namespace {

// A feed's wait returns at least this often, so that a feed nobody
// watches any more ends soon.
constexpr std::chrono::milliseconds poll{2000};
// Feeds serve viewers whose session the routes judged already.
const Caller feed_caller{true, {}};
using Clock = std::chrono::steady_clock;

}  // namespace

std::shared_ptr<const std::string> HubFrame::wire(const std::string& kind,
                                                  const std::function<std::string()>& make) const {
    std::lock_guard lock(mutex_);
    auto& slot = wire_[kind];
    if (!slot) slot = std::make_shared<const std::string>(make());
    return slot;
}

struct FrameHub::Impl : std::enable_shared_from_this<FrameHub::Impl> {
    struct Subscriber {
        OnFrame on_frame;
        OnEnd on_end;
        bool ready = true;
        // How long it takes with a frame (zero until it said): the pace it
        // can take frames at.
        Clock::duration pace{};
    };

    struct Feed {
        std::string session;
        FrameFormat format;
        std::map<std::uint64_t, std::shared_ptr<Subscriber>> subscribers;
        std::shared_ptr<const HubFrame> latest;
        // A subscriber came, left or became ready.
        std::condition_variable changed;
        Clock::time_point fetched{};  // when the last fetch began
        std::thread thread;
    };

    struct Timer {
        std::chrono::milliseconds period;
        std::chrono::steady_clock::time_point next;
        std::function<void()> tick;
    };

    class Hold : public Subscription {
    public:
        Hold(std::weak_ptr<Impl> hub, std::shared_ptr<Feed> feed, std::uint64_t id)
            : hub_(std::move(hub)), feed_(std::move(feed)), id_(id) {}
        ~Hold() override {
            if (auto self = hub_.lock()) {
                std::lock_guard lock(self->mutex);
                feed_->subscribers.erase(id_);
                feed_->changed.notify_all();
            }
        }
        void ready(Clock::duration took) override {
            if (auto self = hub_.lock()) self->ready(*feed_, id_, took);
        }

    private:
        std::weak_ptr<Impl> hub_;
        std::shared_ptr<Feed> feed_;
        std::uint64_t id_;
    };

    FrameBroker& broker;
    mutable std::mutex mutex;
    std::map<std::string, std::shared_ptr<Feed>> feeds;  // by session and format
    std::vector<std::shared_ptr<Feed>> finished;         // their threads still to join
    std::map<std::uint64_t, Timer> timers;
    std::uint64_t next_id = 1;
    bool stopping = false;
    std::condition_variable wake;
    std::thread ticker;

    explicit Impl(FrameBroker& b) : broker(b) {}

    void start() {
        ticker = std::thread([self = shared_from_this()] { self->tick_loop(); });
    }

    void stop() {
        std::vector<std::shared_ptr<Feed>> all;
        {
            std::lock_guard lock(mutex);
            stopping = true;
            for (auto& [key, feed] : feeds) {
                feed->changed.notify_all();
                all.push_back(feed);
            }
        }
        wake.notify_all();
        if (ticker.joinable()) ticker.join();
        {
            std::lock_guard lock(mutex);
            all.insert(all.end(), finished.begin(), finished.end());
            feeds.clear();
            finished.clear();
        }
        for (auto& feed : all) {
            if (feed->thread.joinable()) feed->thread.join();
        }
    }

    void tick_loop() {
        std::unique_lock lock(mutex);
        while (!stopping) {
            const auto now = std::chrono::steady_clock::now();
            std::vector<std::function<void()>> due;
            auto next = now + std::chrono::milliseconds(500);
            for (auto& [id, timer] : timers) {
                if (timer.next <= now) {
                    due.push_back(timer.tick);
                    timer.next = now + timer.period;
                }
                next = std::min(next, timer.next);
            }
            lock.unlock();
            for (auto& tick : due) tick();
            lock.lock();
            wake.wait_until(lock, next, [&] { return stopping; });
        }
    }

    // `took`: how long the subscriber took with the frame it is done with
    // (zero: it took none, and says nothing of its pace).
    void ready(Feed& feed, std::uint64_t id, Clock::duration took) {
        std::lock_guard lock(mutex);
        const auto found = feed.subscribers.find(id);
        if (found == feed.subscribers.end()) return;
        Subscriber& subscriber = *found->second;
        subscriber.ready = true;
        // Faster at once, slower gradually: one slow frame (a page busy
        // for a moment) does not slow the feed down.
        if (took > Clock::duration{}) {
            subscriber.pace = subscriber.pace == Clock::duration{} || took < subscriber.pace
                                  ? took
                                  : (3 * subscriber.pace + took) / 4;
        }
        feed.changed.notify_all();
    }

    // Hands `frame` to `subscriber`. Busy from just before: a ready() that
    // races with the hand-over leaves it ready, which costs at most one
    // frame fetched early, where the other order could leave a viewer
    // waiting for a frame its feed never fetches.
    void hand(Feed& feed, std::uint64_t id, Subscriber& subscriber,
              const std::shared_ptr<const HubFrame>& frame) {
        if (subscriber.on_frame(frame)) ready(feed, id, {});
    }

    // When the feed may fetch a newer frame: once a subscriber is ready,
    // and no sooner after the last fetch than the fastest subscriber takes
    // frames. Without the second, viewers out of step with one another
    // would each make it fetch (and the session render) a frame of its
    // own, many times as many as any of them takes. Nothing: none is ready.
    static std::optional<Clock::time_point> fetch_time(const Feed& feed) {
        bool ready = false;
        std::optional<Clock::duration> fastest;
        for (const auto& [id, s] : feed.subscribers) {
            ready = ready || s->ready;
            if (s->pace != Clock::duration{})
                fastest = std::min(fastest.value_or(s->pace), s->pace);
        }
        if (!ready) return std::nullopt;
        return fastest ? feed.fetched + *fastest : feed.fetched;
    }

    // One feed's long poll, until nobody watches, the session ended or the
    // server stops: a newer frame asked for whenever a viewer is ready, at
    // the pace of the fastest.
    void run(const std::shared_ptr<Feed>& feed) {
        std::optional<std::uint64_t> after;
        while (true) {
            std::uint32_t viewers = 0;
            {
                // Checked and retired at once: a viewer who comes after
                // this finds no feed and starts a new one.
                std::unique_lock lock(mutex);
                while (!stopping && !feed->subscribers.empty()) {
                    const auto when = fetch_time(*feed);
                    if (!when) {
                        feed->changed.wait(lock);
                    } else if (Clock::now() < *when) {
                        feed->changed.wait_until(lock, *when);
                    } else {
                        break;
                    }
                }
                if (stopping || feed->subscribers.empty()) {
                    retire(feed);
                    const bool left = !stopping;
                    lock.unlock();
                    if (left) leave(*feed, after);
                    return;
                }
                viewers = static_cast<std::uint32_t>(feed->subscribers.size());
                feed->fetched = Clock::now();
            }
            broker.watch({feed->session, 0, feed->format, viewers, after});
            try {
                auto got = broker.wait({feed->session, 0, after, feed->format}, feed_caller, poll);
                auto frame = std::make_shared<HubFrame>();
                frame->frame = got.frame;
                frame->width = got.width;
                frame->height = got.height;
                frame->format = feed->format;
                frame->file = std::move(got.file);
                frame->interactive = got.interactive;
                after = frame->frame;
                std::vector<std::pair<std::uint64_t, std::shared_ptr<Subscriber>>> to;
                {
                    std::lock_guard lock(mutex);
                    feed->latest = frame;
                    for (auto& [id, s] : feed->subscribers) {
                        s->ready = false;
                        to.emplace_back(id, s);
                    }
                }
                for (auto& [id, s] : to) hand(*feed, id, *s, frame);
            } catch (const ApiError& e) {
                if (e.code() == ApiCode::deadline_exceeded) continue;
                end(feed, after, e.what());
                return;
            } catch (const std::exception& e) {
                end(feed, after, e.what());
                return;
            }
        }
    }

    // Tells the control loop that the feed's viewers are gone, so that
    // they hold back the session no more.
    void leave(const Feed& feed, std::optional<std::uint64_t> after) {
        broker.watch({feed.session, 0, feed.format, 0, after});
    }

    void end(const std::shared_ptr<Feed>& feed, std::optional<std::uint64_t> after,
             const std::string& reason) {
        std::vector<std::shared_ptr<Subscriber>> to;
        bool left = false;
        {
            std::lock_guard lock(mutex);
            for (auto& [id, s] : feed->subscribers) to.push_back(s);
            feed->subscribers.clear();
            left = !stopping;
            retire(feed);
        }
        spdlog::debug("frames of {} as {}: {}", feed->session, feed->format.text(), reason);
        for (auto& s : to) s->on_end(reason);
        if (left) leave(*feed, after);
    }

    // Out of the map, its thread joined later (not by itself).
    void retire(const std::shared_ptr<Feed>& feed) {
        const auto key = feed->session + "|" + feed->format.text();
        const auto found = feeds.find(key);
        if (found != feeds.end() && found->second == feed) feeds.erase(found);
        if (!stopping) finished.push_back(feed);
    }

    void join_finished() {
        std::vector<std::shared_ptr<Feed>> done;
        {
            std::lock_guard lock(mutex);
            done.swap(finished);
        }
        for (auto& feed : done) {
            if (feed->thread.joinable() && feed->thread.get_id() != std::this_thread::get_id()) {
                feed->thread.join();
            }
        }
    }
};

FrameHub::FrameHub(FrameBroker& broker) : impl_(std::make_shared<Impl>(broker)) { impl_->start(); }

FrameHub::~FrameHub() { impl_->stop(); }

std::shared_ptr<FrameHub::Subscription> FrameHub::subscribe(const std::string& session,
                                                            const FrameFormat& format,
                                                            OnFrame on_frame, OnEnd on_end) {
    impl_->join_finished();
    auto subscriber = std::make_shared<Impl::Subscriber>(
        Impl::Subscriber{std::move(on_frame), std::move(on_end)});
    std::shared_ptr<const HubFrame> latest;
    std::shared_ptr<Impl::Feed> feed;
    std::uint64_t id = 0;
    {
        std::unique_lock lock(impl_->mutex);
        if (impl_->stopping) {
            lock.unlock();
            subscriber->on_end("the server is stopping");
            return {};
        }
        const auto key = session + "|" + format.text();
        auto& slot = impl_->feeds[key];
        if (!slot) {
            slot = std::make_shared<Impl::Feed>();
            slot->session = session;
            slot->format = format;
        }
        feed = slot;
        id = impl_->next_id++;
        latest = feed->latest;
        subscriber->ready = !latest;
        feed->subscribers[id] = subscriber;
        feed->changed.notify_all();
        if (!feed->thread.joinable()) {
            feed->thread = std::thread([self = impl_, feed] { self->run(feed); });
        }
    }
    if (latest) impl_->hand(*feed, id, *subscriber, latest);
    return std::make_shared<Impl::Hold>(impl_, feed, id);
}

std::shared_ptr<void> FrameHub::every(std::chrono::milliseconds period,
                                      std::function<void()> tick) {
    std::uint64_t id = 0;
    {
        std::lock_guard lock(impl_->mutex);
        id = impl_->next_id++;
        impl_->timers[id] = {period, std::chrono::steady_clock::now() + period, std::move(tick)};
    }
    impl_->wake.notify_all();
    std::weak_ptr<Impl> hub = impl_;
    return std::shared_ptr<void>(nullptr, [hub, id](void*) {
        if (auto self = hub.lock()) {
            std::lock_guard lock(self->mutex);
            self->timers.erase(id);
        }
    });
}

std::size_t FrameHub::feeds() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->feeds.size();
}

}  // namespace tessera::server
