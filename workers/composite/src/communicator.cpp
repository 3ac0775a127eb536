#include "tessera/composite/communicator.hpp"

#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <vector>

namespace tessera::composite {

struct InMemoryNetwork::State {
    std::mutex mutex;
    std::condition_variable arrived;
    // (from, to, tag) -> images in sending order.
    std::map<std::tuple<int, int, int>, std::deque<Image>> mailboxes;
    std::string aborted;
    std::vector<std::unique_ptr<Communicator>> endpoints;
};

namespace {

class Endpoint final : public Communicator {
public:
    Endpoint(InMemoryNetwork::State& state, int rank, int size)
        : state_(state), rank_(rank), size_(size) {}

    int rank() const override { return rank_; }
    int size() const override { return size_; }

    void send(int to, int tag, Image image) override {
        check_peer(to, "send");
        {
            const std::scoped_lock lock(state_.mutex);
            state_.mailboxes[{rank_, to, tag}].push_back(std::move(image));
        }
        state_.arrived.notify_all();
    }

    Image receive(int from, int tag) override {
        check_peer(from, "receive");
        std::unique_lock lock(state_.mutex);
        auto& box = state_.mailboxes[{from, rank_, tag}];
        state_.arrived.wait(lock, [&] { return !box.empty() || !state_.aborted.empty(); });
        if (box.empty()) {
            throw std::runtime_error("receive on rank " + std::to_string(rank_) + " from rank " +
                                     std::to_string(from) + ": " + state_.aborted);
        }
        Image image = std::move(box.front());
        box.pop_front();
        return image;
    }

private:
    void check_peer(int peer, const char* what) const {
        if (peer < 0 || peer >= size_ || peer == rank_) {
            throw std::invalid_argument(std::string(what) + " on rank " + std::to_string(rank_) +
                                        ": peer " + std::to_string(peer) +
                                        " is not another rank of 0.." + std::to_string(size_ - 1));
        }
    }

    InMemoryNetwork::State& state_;
    int rank_;
    int size_;
};

}  // namespace

InMemoryNetwork::InMemoryNetwork(int size) : state_(std::make_unique<State>()) {
    if (size < 1) {
        throw std::invalid_argument("InMemoryNetwork: size " + std::to_string(size) +
                                    ", expected at least 1");
    }
    for (int rank = 0; rank < size; ++rank) {
        state_->endpoints.push_back(std::make_unique<Endpoint>(*state_, rank, size));
    }
}

InMemoryNetwork::~InMemoryNetwork() = default;

int InMemoryNetwork::size() const { return static_cast<int>(state_->endpoints.size()); }

Communicator& InMemoryNetwork::communicator(int rank) {
    if (rank < 0 || rank >= size()) {
        throw std::out_of_range("InMemoryNetwork::communicator: rank " + std::to_string(rank) +
                                " of " + std::to_string(size()));
    }
    return *state_->endpoints[static_cast<std::size_t>(rank)];
}

void InMemoryNetwork::abort(const std::string& reason) {
    {
        const std::scoped_lock lock(state_->mutex);
        state_->aborted = reason.empty() ? "network aborted" : reason;
    }
    state_->arrived.notify_all();
}

void run_participants(int size, const std::function<void(Communicator&)>& participant) {
    InMemoryNetwork network(size);
    std::mutex mutex;
    std::exception_ptr first;
    const auto run = [&](int rank) {
        try {
            participant(network.communicator(rank));
        } catch (const std::exception& e) {
            {
                const std::scoped_lock lock(mutex);
                if (!first) first = std::current_exception();
            }
            network.abort("rank " + std::to_string(rank) + " failed: " + e.what());
        } catch (...) {
            {
                const std::scoped_lock lock(mutex);
                if (!first) first = std::current_exception();
            }
            network.abort("rank " + std::to_string(rank) + " failed");
        }
    };
    {
        std::vector<std::jthread> threads;
        for (int rank = 1; rank < size; ++rank) threads.emplace_back(run, rank);
        run(0);
    }
    if (first) std::rethrow_exception(first);
}

}  // namespace tessera::composite
