// What the compositing schedules know of the network: ranks and tagged,
// ordered image messages between them, after IceT's communicator struct.
// The worker implements it over ZeroMQ; InMemoryNetwork implements it
// between threads of one process, for tests and the in-process pipeline.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "tessera/composite/image.hpp"

namespace tessera::composite {

class Communicator {
public:
    virtual ~Communicator() = default;
    virtual int rank() const = 0;
    virtual int size() const = 0;
    // Hands the image to participant `to` without waiting for it to be
    // received.
    virtual void send(int to, int tag, Image image) = 0;
    // Waits for the next image participant `from` sent with `tag`; images
    // of one (sender, tag) arrive in the order they were sent.
    virtual Image receive(int from, int tag) = 0;
};

// Mailboxes between `size` participants of one process. Images move, they
// are not copied.
class InMemoryNetwork {
public:
    explicit InMemoryNetwork(int size);
    ~InMemoryNetwork();
    InMemoryNetwork(const InMemoryNetwork&) = delete;
    InMemoryNetwork& operator=(const InMemoryNetwork&) = delete;

    int size() const;
    Communicator& communicator(int rank);
    // Makes every waiting and later receive throw std::runtime_error with
    // `reason`: a participant failed and will not send.
    void abort(const std::string& reason);

    // Opaque: the mailboxes and the endpoints that share them.
    struct State;

private:
    std::unique_ptr<State> state_;
};

// Runs participant(communicator) for every rank of a new network, rank 0
// on the calling thread and each other on its own. When one throws, the
// network is aborted so the others stop waiting, and the first exception
// is rethrown once all have returned.
void run_participants(int size, const std::function<void(Communicator&)>& participant);

}  // namespace tessera::composite
