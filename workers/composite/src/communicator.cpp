#include "tessera/composite/communicator.hpp"

#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <vector>

namespace tessera::composite {

// Lent images hold the state, so that a receiver may drop one after the
// network is gone.
struct InMemoryNetwork::State : std::enable_shared_from_this<State> {
    std::mutex mutex;
    std::condition_variable arrived;
    std::condition_variable returned;
    // (from, to, tag) -> images in sending order.
    std::map<std::tuple<int, int, int>, std::deque<std::shared_ptr<const Image>>> mailboxes;
    // (lender, image) -> how many of its loans are still out.
    std::map<std::pair<int, const Image*>, int> out_on_loan;
    std::string aborted;
    std::vector<std::unique_ptr<Communicator>> endpoints;

    // The deleter of a lent image: it tells the lender.
    struct Return {
        std::shared_ptr<State> state;
        int lender;
        void operator()(const Image* image) const {
            {
                const std::scoped_lock lock(state->mutex);
                const auto out = state->out_on_loan.find({lender, image});
                if (--out->second == 0) state->out_on_loan.erase(out);
            }
            state->returned.notify_all();
        }
    };

    // Takes the lent images out of the mailboxes, with the mutex held. The
    // caller drops them after unlocking: returning a loan takes the mutex.
    std::vector<std::shared_ptr<const Image>> take_loans() {
        std::vector<std::shared_ptr<const Image>> loans;
        for (auto& [key, box] : mailboxes) {
            std::deque<std::shared_ptr<const Image>> sent;
            for (auto& image : box) {
                if (std::get_deleter<Return>(image) != nullptr) {
                    loans.push_back(std::move(image));
                } else {
                    sent.push_back(std::move(image));
                }
            }
            box = std::move(sent);
        }
        return loans;
    }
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
            state_.mailboxes[{rank_, to, tag}].push_back(
                std::make_shared<const Image>(std::move(image)));
        }
        state_.arrived.notify_all();
    }

    // The receiver reads the whole image, so `region` needs no cut.
    void lend(int to, int tag, const Image& image, const PixelViewport& /*region*/) override {
        check_peer(to, "lend");
        {
            const std::scoped_lock lock(state_.mutex);
            if (!state_.aborted.empty()) {
                throw std::runtime_error("lend on rank " + std::to_string(rank_) + ": " +
                                         state_.aborted);
            }
            std::shared_ptr<const Image> loan(
                &image, InMemoryNetwork::State::Return{state_.shared_from_this(), rank_});
            ++state_.out_on_loan[{rank_, &image}];
            state_.mailboxes[{rank_, to, tag}].push_back(std::move(loan));
        }
        state_.arrived.notify_all();
    }

    std::shared_ptr<const Image> receive(int from, int tag) override {
        check_peer(from, "receive");
        std::unique_lock lock(state_.mutex);
        auto& box = state_.mailboxes[{from, rank_, tag}];
        state_.arrived.wait(lock, [&] { return !box.empty() || !state_.aborted.empty(); });
        if (!state_.aborted.empty()) {
            throw std::runtime_error("receive on rank " + std::to_string(rank_) + " from rank " +
                                     std::to_string(from) + ": " + state_.aborted);
        }
        std::shared_ptr<const Image> image = std::move(box.front());
        box.pop_front();
        return image;
    }

    void wait_returned(const Image& image) override {
        std::unique_lock lock(state_.mutex);
        state_.returned.wait(lock, [&] { return !state_.out_on_loan.contains({rank_, &image}); });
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

InMemoryNetwork::InMemoryNetwork(int size) : state_(std::make_shared<State>()) {
    if (size < 1) {
        throw std::invalid_argument("InMemoryNetwork: size " + std::to_string(size) +
                                    ", expected at least 1");
    }
    for (int rank = 0; rank < size; ++rank) {
        state_->endpoints.push_back(std::make_unique<Endpoint>(*state_, rank, size));
    }
}

// Loans still in the mailboxes hold the state; returning them lets it go.
InMemoryNetwork::~InMemoryNetwork() {
    std::vector<std::shared_ptr<const Image>> loans;
    {
        const std::scoped_lock lock(state_->mutex);
        loans = state_->take_loans();
    }
}

int InMemoryNetwork::size() const { return static_cast<int>(state_->endpoints.size()); }

Communicator& InMemoryNetwork::communicator(int rank) {
    if (rank < 0 || rank >= size()) {
        throw std::out_of_range("InMemoryNetwork::communicator: rank " + std::to_string(rank) +
                                " of " + std::to_string(size()));
    }
    return *state_->endpoints[static_cast<std::size_t>(rank)];
}

void InMemoryNetwork::abort(const std::string& reason) {
    std::vector<std::shared_ptr<const Image>> loans;
    {
        const std::scoped_lock lock(state_->mutex);
        state_->aborted = reason.empty() ? "network aborted" : reason;
        // No receive takes them any more: their senders may stop waiting.
        loans = state_->take_loans();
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
