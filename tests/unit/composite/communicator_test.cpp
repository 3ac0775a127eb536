#include "tessera/composite/communicator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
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
    EXPECT_EQ(b.receive(0, 8).color[0], 3);
    EXPECT_EQ(b.receive(0, 7).color[0], 1);
    EXPECT_EQ(b.receive(0, 7).color[0], 2);
    EXPECT_EQ(a.rank(), 0);
    EXPECT_EQ(b.size(), 2);
}

TEST(InMemoryNetwork, ReceiveWaitsForTheSender) {
    InMemoryNetwork network(2);
    std::jthread sender([&] { network.communicator(1).send(0, 1, tagged(9)); });
    EXPECT_EQ(network.communicator(0).receive(1, 1).viewport.x, 9);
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

TEST(InMemoryNetwork, RefusesPeersOutsideTheNetwork) {
    InMemoryNetwork network(3);
    EXPECT_THROW(network.communicator(0).send(3, 1, tagged(1)), std::invalid_argument);
    EXPECT_THROW(network.communicator(0).send(0, 1, tagged(1)), std::invalid_argument);
    EXPECT_THROW(network.communicator(1).receive(-1, 1), std::invalid_argument);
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
