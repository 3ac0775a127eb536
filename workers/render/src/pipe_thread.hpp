// A pipe's thread: GL contexts are bound to one thread, so every call on a
// pipe's windows, their creation and destruction included, runs here.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>

namespace tessera::render {

class PipeThread {
public:
    PipeThread();
    // Runs the jobs still queued, then joins.
    ~PipeThread();
    PipeThread(const PipeThread&) = delete;
    PipeThread& operator=(const PipeThread&) = delete;

    // Queues `job`; the future carries its exception, if any.
    std::future<void> post(std::function<void()> job);

private:
    void loop();

    std::mutex mutex_;
    std::condition_variable wake_;
    std::deque<std::packaged_task<void()>> jobs_;
    bool stopping_ = false;
    std::thread thread_;
};

}  // namespace tessera::render
