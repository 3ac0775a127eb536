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
    // Sends the pixels of `image` inside `region` (channel coordinates)
    // without copying them where the network allows: the receiver may read
    // the caller's image, so the caller keeps it alive and unchanged until
    // wait_returned(image) has returned. The receiver reads only `region`;
    // its image covers it and may extend beyond it.
    virtual void lend(int to, int tag, const Image& image, const PixelViewport& region) = 0;
    // Waits for the next image participant `from` sent or lent with `tag`;
    // images of one (sender, tag) arrive in the order they were sent. A
    // lent image is returned to its sender when the last copy of the
    // pointer is dropped.
    virtual std::shared_ptr<const Image> receive(int from, int tag) = 0;
    // Waits until every loan of `image` by this participant has been
    // returned. Drop the images received first where their senders may
    // wait for them: two participants that each hold the other's loan
    // while waiting would wait forever.
    virtual void wait_returned(const Image& image) = 0;
};

// Mailboxes between `size` participants of one process. Sent images move
// and lent images are shared, neither is copied.
class InMemoryNetwork {
public:
    explicit InMemoryNetwork(int size);
    ~InMemoryNetwork();
    InMemoryNetwork(const InMemoryNetwork&) = delete;
    InMemoryNetwork& operator=(const InMemoryNetwork&) = delete;

    int size() const;
    Communicator& communicator(int rank);
    // Makes every waiting and later receive, and every later lend, throw
    // std::runtime_error with `reason`: a participant failed and will not
    // send. Loans not yet received go back to their senders.
    void abort(const std::string& reason);

    // Opaque: the mailboxes and the endpoints that share them.
    struct State;

private:
    std::shared_ptr<State> state_;
};

// Runs participant(communicator) for every rank of a new network, rank 0
// on the calling thread and each other on its own. When one throws, the
// network is aborted so the others stop waiting, and the first exception
// is rethrown once all have returned.
void run_participants(int size, const std::function<void(Communicator&)>& participant);

}  // namespace tessera::composite
