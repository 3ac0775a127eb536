// `compositing binary_swap` against Equalizer's own binary-swap config
// (4-window.DB.bs.eqc), and the fold for child counts that are not powers
// of two; what every schedule shares is in compositing_test.cpp.
#include <gtest/gtest.h>

#include <bit>
#include <string>

#include "compositing_plans.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using namespace compositing_plans;

// Equalizer's 4-window.DB.bs.eqc, its compound as the distribution writes it.
const char* const equalizer_resources = R"(#Equalizer 1.1 ascii
server { config {
    appNode {
        pipe { window { name "window1" viewport [ 0 50 600 375 ] channel { name "channel1" } } }
        pipe { window { name "window2" viewport [ 640 50 600 375 ] channel { name "channel2" } } }
        pipe { window { name "window3" viewport [ 0 512 600 375 ] channel { name "channel3" } } }
        pipe { window { name "window4" viewport [ 640 512 600 375 ] channel { name "channel4" } } }
    }
    observer {} layout { view { observer 0 } }
    canvas { layout 0 wall {} segment { channel "channel1" } }
)";

const char* const equalizer_compound = R"(
compound {
    channel ( segment 0 view 0 )
    buffer [ COLOR DEPTH ]
    compound {
        compound { range [ 0 .25 ] outputframe { name "f1.c1" viewport [ 0 0 1 .5 ] } }
        compound {
            task [ ASSEMBLE READBACK ] range [ 0 0.5 ]
            inputframe { name "f1.c2" }
            outputframe { name "f2.c1" viewport [ 0 .5 1 .25 ] }
        }
    }
    compound {
        channel "channel2"
        compound { range [ .25 .5 ] outputframe { name "f1.c2" viewport [ 0 .5 1 .5 ] } }
        compound {
            range [ 0 .5 ] task [ ASSEMBLE READBACK ]
            inputframe { name "f1.c1" }
            outputframe { name "f2.c2" viewport [ 0 0 1 .25 ] }
        }
        inputframe { name "f2.c4" }
        outputframe { buffer [ COLOR ] viewport [ 0 .25 1 .25 ] }
    }
    compound {
        channel "channel3"
        compound { range [ .5 .75 ] outputframe { name "f1.c3" viewport [ 0 0 1 .5 ] } }
        compound {
            range [ .5 1 ] task [ ASSEMBLE READBACK ]
            inputframe { name "f1.c4" }
            outputframe { name "f2.c3" viewport [ 0 .75 1 .25 ] }
        }
        inputframe { name "f2.c1" }
        outputframe { buffer [ COLOR ] viewport [ 0 .5 1 .25 ] }
    }
    compound {
        channel "channel4"
        compound { range [ .75 1 ] outputframe { name "f1.c4" viewport [ 0 .5 1 .5 ] } }
        compound {
            range [ .5 1 ] task [ ASSEMBLE READBACK ]
            inputframe { name "f1.c3" }
            outputframe { name "f2.c4" viewport [ 0 .25 1 .25 ] }
        }
        inputframe { name "f2.c2" }
        outputframe { buffer [ COLOR ] viewport [ 0 0 1 .25 ] }
    }
    inputframe { name "f2.c3" }
    inputframe { name "frame.channel2" }
    inputframe { name "frame.channel3" }
    inputframe { name "frame.channel4" }
} } }
)";

const char* const equalizer_shorthand = R"(
compound {
    channel ( segment 0 view 0 )
    buffer [ COLOR DEPTH ]
    compositing binary_swap
    compound { range [ 0 .25 ] }
    compound { channel "channel2" range [ .25 .5 ] }
    compound { channel "channel3" range [ .5 .75 ] }
    compound { channel "channel4" range [ .75 1 ] }
} } }
)";

TEST(BinarySwap, FourChildrenPlanWhatEqualizers4WindowDBbsConfigSpellsOut) {
    expect_same_tasks(plan(std::string(equalizer_resources) + equalizer_shorthand),
                      plan(std::string(equalizer_resources) + equalizer_compound),
                      FrameNames::ignored);
}

TEST(BinarySwap, FourChildrenOnAnOddWindowPlanWhatEqualizersConfigSpellsOut) {
    const PixelViewport window{0, 0, 641, 479};
    expect_same_tasks(plan(std::string(equalizer_resources) + equalizer_shorthand, window),
                      plan(std::string(equalizer_resources) + equalizer_compound, window),
                      FrameNames::ignored);
}

// Of n children, the first n - 2^floor(log2 n) odd ones send their whole
// image to their left neighbour once and composite nothing.
TEST(BinarySwap, FoldedChildrenSendTheirWholeImageOnce) {
    for (const int n : {3, 5, 6, 7}) {
        for (const bool destination_draws : {true, false}) {
            const FramePlan p = plan(shorthand("binary_swap", n, destination_draws), odd_window);
            const int folded = n - static_cast<int>(std::bit_floor(static_cast<unsigned>(n)));
            for (int child = 0; child < n; ++child) {
                const std::string channel = channel_of_child(child, destination_draws);
                SCOPED_TRACE(std::to_string(n) + " children, " + channel);
                const bool folds = child < 2 * folded && child % 2 == 1;
                const auto readbacks = tasks_of(p, channel, TaskKind::readback);
                EXPECT_EQ(tasks_of(p, channel, TaskKind::assemble).empty(), folds);
                if (!folds) continue;
                ASSERT_EQ(readbacks.size(), 1u);
                EXPECT_EQ(readbacks[0]->destination_viewport, p.destinations.at(0).size);
                EXPECT_EQ(readbacks[0]->buffers, BufferMask(Buffer::color) | Buffer::depth);
            }
        }
    }
}

}  // namespace
}  // namespace tessera::core
