#include "tessera/composite/image_buffer.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <numeric>
#include <utility>
#include <vector>

namespace tessera::composite {
namespace {

// Memory lent to a buffer, and a way to see when the last borrower let go.
struct Lender {
    std::shared_ptr<std::vector<std::uint8_t>> memory;
    std::weak_ptr<const void> watch;

    explicit Lender(std::size_t size) : memory(std::make_shared<std::vector<std::uint8_t>>(size)) {
        std::iota(memory->begin(), memory->end(), std::uint8_t{1});
        watch = memory;
    }
    ImageBuffer<std::uint8_t> lend() {
        auto held = std::exchange(memory, nullptr);
        return ImageBuffer<std::uint8_t>::borrow(held->data(), held->size(), held);
    }
};

TEST(ImageBuffer, ABorrowedBufferReadsTheLentMemoryWithoutACopy) {
    Lender lender(16);
    const std::uint8_t* lent = lender.memory->data();
    const ImageBuffer<std::uint8_t> buffer = lender.lend();
    EXPECT_TRUE(buffer.borrowed());
    EXPECT_EQ(buffer.size(), 16u);
    EXPECT_EQ(buffer.data(), lent);
    EXPECT_EQ(buffer[3], 4);
    EXPECT_EQ(buffer.end() - buffer.begin(), 16);
    EXPECT_FALSE(lender.watch.expired());
}

TEST(ImageBuffer, WritingCopiesTheLentMemoryFirstAndLeavesItAsItWas) {
    Lender lender(16);
    const auto lent = lender.watch.lock();
    const auto* original = static_cast<const std::vector<std::uint8_t>*>(lent.get());
    ImageBuffer<std::uint8_t> buffer = lender.lend();
    buffer[0] = 200;
    EXPECT_FALSE(buffer.borrowed());
    EXPECT_NE(buffer.data(), original->data());
    EXPECT_EQ(buffer[0], 200);
    EXPECT_EQ(buffer[15], 16);
    EXPECT_EQ((*original)[0], 1) << "the lender's memory was written";
}

TEST(ImageBuffer, ACopyBorrowsTheSameMemoryAndTheLastBorrowerLetsItGo) {
    Lender lender(8);
    ImageBuffer<std::uint8_t> first = lender.lend();
    ImageBuffer<std::uint8_t> second = first;
    EXPECT_EQ(std::as_const(second).data(), std::as_const(first).data());
    first.clear();
    EXPECT_TRUE(first.empty());
    EXPECT_FALSE(lender.watch.expired());
    ImageBuffer<std::uint8_t> moved = std::move(second);
    EXPECT_FALSE(lender.watch.expired());
    moved.resize(4);  // a write: its own copy, the lent memory goes
    EXPECT_TRUE(lender.watch.expired());
    EXPECT_EQ(moved, (std::vector<std::uint8_t>{1, 2, 3, 4}));
}

TEST(ImageBuffer, MemoryLentForWritingIsWrittenInPlaceAndItsCopiesOnlyRead) {
    Lender lender(8);
    const auto memory = lender.watch.lock();
    auto* bytes = static_cast<std::vector<std::uint8_t>*>(const_cast<void*>(memory.get()));
    ImageBuffer<std::uint8_t> buffer =
        ImageBuffer<std::uint8_t>::lend(bytes->data(), bytes->size(), std::move(lender.memory));
    EXPECT_TRUE(buffer.lent());
    EXPECT_TRUE(buffer.borrowed());
    buffer[0] = 200;
    buffer.resize(8);  // its size: still in place
    EXPECT_EQ(buffer.data(), bytes->data());
    EXPECT_EQ((*bytes)[0], 200) << "a write did not reach the lent memory";

    // A copy reads the same memory and writes into a buffer of its own.
    ImageBuffer<std::uint8_t> copy = buffer;
    EXPECT_FALSE(copy.lent());
    EXPECT_EQ(std::as_const(copy).data(), bytes->data());
    copy[1] = 100;
    EXPECT_EQ((*bytes)[1], 2) << "a copy wrote into memory lent to the original";
    EXPECT_EQ(copy[0], 200);

    // Moved from, a buffer holds nothing and writes nowhere.
    ImageBuffer<std::uint8_t> moved = std::move(buffer);
    EXPECT_TRUE(moved.lent());
    EXPECT_TRUE(buffer.empty());  // NOLINT(bugprone-use-after-move): what a move leaves
    EXPECT_FALSE(buffer.lent());
    // Another size copies out of the memory lent and lets it go.
    moved.resize(4);
    EXPECT_FALSE(moved.borrowed());
    EXPECT_EQ(moved, (std::vector<std::uint8_t>{200, 2, 3, 4}));
}

TEST(ImageBuffer, AssigningFromItsOwnBorrowedMemoryKeepsTheValues) {
    Lender lender(6);
    ImageBuffer<std::uint8_t> buffer = lender.lend();
    buffer.assign(std::as_const(buffer).begin() + 2, std::as_const(buffer).end());
    EXPECT_FALSE(buffer.borrowed());
    EXPECT_TRUE(lender.watch.expired());
    EXPECT_EQ(buffer, (std::vector<std::uint8_t>{3, 4, 5, 6}));
}

TEST(ImageBuffer, AnOwnedBufferBehavesAsTheVectorItWas) {
    ImageBuffer<float> buffer(3, 0.5f);
    buffer.push_back(2.f);
    const std::vector<float> more{7.f, 8.f};
    buffer.insert(buffer.end(), more.begin(), more.end());
    EXPECT_FALSE(buffer.borrowed());
    EXPECT_EQ(buffer, (std::vector<float>{0.5f, 0.5f, 0.5f, 2.f, 7.f, 8.f}));
    const float* before = buffer.data();
    buffer.resize(4);
    EXPECT_EQ(buffer.data(), before);
    EXPECT_EQ(buffer, ImageBuffer<float>(std::vector<float>{0.5f, 0.5f, 0.5f, 2.f}));
}

}  // namespace
}  // namespace tessera::composite
