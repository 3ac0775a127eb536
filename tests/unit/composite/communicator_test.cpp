#include "tessera/composite/communicator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <stdexcept>
#include <thread>

namespace tessera::composite {
namespace {

using ::testing::HasSubstr;

Image tagged(int value) {
    Image image = make_image({value, 0, 1, 1}, ColorFormat::rgba8, false);
    image.color[0] = static_cast<std::uint8_t>(value);
    return image;
}

TEST(InMemoryNetwork, ImagesOfOneSenderAndTagArriveInSendingOrder) {
    InMemoryNetwork network(2);
    Communicator& a = network.communicator(0);
    Communicator& b = network.communicator(1);
    a.send(1, 7, tagged(1));
    a.send(1, 7, tagged(2));
    a.send(1, 8, tagged(3));
    EXPECT_EQ(b.receive(0, 8)->color[0], 3);
    EXPECT_EQ(b.receive(0, 7)->color[0], 1);
    EXPECT_EQ(b.receive(0, 7)->color[0], 2);
    EXPECT_EQ(a.rank(), 0);
    EXPECT_EQ(b.size(), 2);
}

TEST(InMemoryNetwork, ReceiveWaitsForTheSender) {
    InMemoryNetwork network(2);
    std::jthread sender([&] { network.communicator(1).send(0, 1, tagged(9)); });
    EXPECT_EQ(network.communicator(0).receive(1, 1)->viewport.x, 9);
}

TEST(InMemoryNetwork, AbortWakesAWaitingReceive) {
    InMemoryNetwork network(2);
    std::jthread aborter([&] { network.abort("rank 1 lost its GPU"); });
    try {
        network.communicator(0).receive(1, 1);
        FAIL() << "receive returned after abort";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("receive on rank 0 from rank 1: rank 1 lost its GPU"));
    }
}

TEST(InMemoryNetwork, SentImagesMoveWithoutACopy) {
    InMemoryNetwork network(2);
    Image image = tagged(4);
    const std::uint8_t* pixels = image.color.data();
    network.communicator(0).send(1, 1, std::move(image));
    EXPECT_EQ(network.communicator(1).receive(0, 1)->color.data(), pixels);
}

TEST(InMemoryNetwork, ALentImageIsTheSendersOwnUntilTheLastPointerDrops) {
    InMemoryNetwork network(2);
    const Image image = tagged(5);
    network.communicator(0).lend(1, 3, image, image.viewport);
    std::shared_ptr<const Image> loan = network.communicator(1).receive(0, 3);
    EXPECT_EQ(loan.get(), &image);
    std::shared_ptr<const Image> copy = loan;
    std::atomic<bool> last_dropped = false;
    std::atomic<bool> returned_early = false;
    std::jthread lender([&] {
        network.communicator(0).wait_returned(image);
        returned_early = !last_dropped.load();
    });
    loan.reset();
    last_dropped = true;
    copy.reset();
    lender.join();
    EXPECT_FALSE(returned_early.load());
}

TEST(InMemoryNetwork, WaitingForOneImageIgnoresTheLoansOfOthers) {
    InMemoryNetwork network(2);
    const Image kept = tagged(1);
    const Image returned = tagged(2);
    network.communicator(0).lend(1, 1, kept, kept.viewport);
    network.communicator(0).lend(1, 2, returned, returned.viewport);
    const auto held = network.communicator(1).receive(0, 1);
    network.communicator(1).receive(0, 2).reset();
    // Would wait forever if the loan still held counted.
    network.communicator(0).wait_returned(returned);
    EXPECT_EQ(held.get(), &kept);
}

TEST(InMemoryNetwork, AbortReturnsLoansNotYetReceivedAndRefusesNewOnes) {
    InMemoryNetwork network(2);
    const Image image = tagged(6);
    network.communicator(0).lend(1, 1, image, image.viewport);
    network.abort("rank 1 lost its GPU");
    // Would wait forever if the unreceived loan were still out.
    network.communicator(0).wait_returned(image);
    EXPECT_THROW(network.communicator(1).receive(0, 1), std::runtime_error);
    try {
        network.communicator(0).lend(1, 1, image, image.viewport);
        FAIL() << "lend after abort";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("lend on rank 0: rank 1 lost its GPU"));
    }
}

TEST(InMemoryNetwork, ALoanMayBeDroppedAfterTheNetworkIsGone) {
    const Image image = tagged(7);
    std::shared_ptr<const Image> loan;
    {
        InMemoryNetwork network(2);
        network.communicator(1).lend(0, 2, image, image.viewport);
        loan = network.communicator(0).receive(1, 2);
        // Still in a mailbox when the network goes: returned then.
        network.communicator(1).lend(0, 2, image, image.viewport);
    }
    EXPECT_EQ(loan->color[0], 7);
    loan.reset();
}

TEST(InMemoryNetwork, RefusesPeersOutsideTheNetwork) {
    InMemoryNetwork network(3);
    EXPECT_THROW(network.communicator(0).send(3, 1, tagged(1)), std::invalid_argument);
    EXPECT_THROW(network.communicator(0).send(0, 1, tagged(1)), std::invalid_argument);
    EXPECT_THROW(network.communicator(1).receive(-1, 1), std::invalid_argument);
    const Image image = tagged(1);
    EXPECT_THROW(network.communicator(2).lend(2, 1, image, image.viewport), std::invalid_argument);
    EXPECT_THROW(network.communicator(3), std::out_of_range);
    EXPECT_THROW(InMemoryNetwork(0), std::invalid_argument);
}

TEST(RunParticipants, EveryRankRunsOnce) {
    std::atomic<int> sum = 0;
    run_participants(5, [&](Communicator& c) {
        EXPECT_EQ(c.size(), 5);
        sum += c.rank();
    });
    EXPECT_EQ(sum.load(), 0 + 1 + 2 + 3 + 4);
}

TEST(RunParticipants, OneFailureStopsTheOthersAndIsRethrown) {
    try {
        run_participants(3, [](Communicator& c) {
            if (c.rank() == 2) throw std::runtime_error("readback failed");
            // Ranks 0 and 1 wait for an image rank 2 never sends.
            c.receive(2, 1);
        });
        FAIL() << "the failure was swallowed";
    } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("readback failed"));
    }
}

}  // namespace
}  // namespace tessera::composite
