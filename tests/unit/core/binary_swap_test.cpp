// The `compositing binary_swap` shorthand (binary_swap.cpp), seen through
// the plans it gives: the frames Equalizer's binary-swap configs spell out,
// rounds that halve what each child holds, a fold for child counts that are
// not powers of two, and routing that brings every data range to every
// destination pixel once.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstddef>
#include <map>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using ::testing::ElementsAre;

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

// `nodes` nodes with one 640x480 channel each, channel1 showing the canvas.
std::string resources(int nodes) {
    std::string text = "#Equalizer 1.1 ascii\nserver { config {\n";
    for (int i = 1; i <= nodes; ++i) {
        const std::string n = std::to_string(i);
        text += std::string(i == 1 ? "appNode" : "node") + " { name \"node" + n +
                "\" pipe { window { viewport [ 0 0 640 480 ] channel { name \"channel" + n +
                "\" } } } }\n";
    }
    return text +
           "observer {} layout { view { observer 0 } }\n"
           "canvas { layout 0 wall {} segment { channel \"channel1\" } }\n";
}

// Child i's range of n; the first starts at 0 and the last ends at 1
// exactly, and neighbours print one shared edge.
std::string range(int i, int n) {
    const auto edge = [n](int k) {
        if (k == 0) return std::string("0");
        if (k == n) return std::string("1");
        return std::to_string(static_cast<double>(k) / n);
    };
    return "range [ " + edge(i) + " " + edge(i + 1) + " ]";
}

// n children on channel2.. channel<n+1>, or, with `destination_draws`,
// child 0 on the destination channel1 and child i on channel<i+1>.
std::string shorthand(int n, bool destination_draws = true) {
    std::string text = resources(n + 1) +
                       "compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]\n"
                       "compositing binary_swap\n";
    for (int i = 0; i < n; ++i) {
        const int channel = destination_draws ? i + 1 : i + 2;
        text += "compound { ";
        if (channel != 1) text += "channel \"channel" + std::to_string(channel) + "\" ";
        text += range(i, n) + " }\n";
    }
    return text + "} } }\n";
}

FramePlan plan(const std::string& text, std::optional<PixelViewport> window = std::nullopt) {
    PlanRequest request;
    request.window = window;
    return plan_frame(parse_config(text, "bs.eqc"), request);
}

// An odd size, so that no round halves its rows evenly all the way down.
const PixelViewport odd_window{0, 0, 61, 37};

// Frame names and compound paths may differ: the explicit form has its
// rounds as compounds of the config.
void expect_same_tasks_but_frame_names(const FramePlan& a, const FramePlan& b) {
    ASSERT_EQ(a.channels.size(), b.channels.size());
    for (std::size_t c = 0; c < a.channels.size(); ++c) {
        EXPECT_EQ(a.channels[c].channel, b.channels[c].channel);
        const auto& x = a.channels[c].tasks;
        const auto& y = b.channels[c].tasks;
        ASSERT_EQ(x.size(), y.size()) << a.channels[c].channel;
        for (std::size_t t = 0; t < x.size(); ++t) {
            SCOPED_TRACE(a.channels[c].channel + " task " + std::to_string(t));
            EXPECT_EQ(x[t].kind, y[t].kind);
            EXPECT_EQ(x[t].pixel_viewport, y[t].pixel_viewport);
            EXPECT_EQ(x[t].destination_viewport, y[t].destination_viewport);
            EXPECT_EQ(x[t].frustum, y[t].frustum);
            EXPECT_EQ(x[t].range, y[t].range);
            EXPECT_EQ(x[t].eye, y[t].eye);
            EXPECT_EQ(x[t].buffers, y[t].buffers);
            ASSERT_EQ(x[t].input_frames.size(), y[t].input_frames.size());
            for (std::size_t i = 0; i < x[t].input_frames.size(); ++i) {
                EXPECT_EQ(x[t].input_frames[i].from_channel, y[t].input_frames[i].from_channel);
                EXPECT_EQ(x[t].input_frames[i].op, y[t].input_frames[i].op);
                EXPECT_EQ(x[t].input_frames[i].order, y[t].input_frames[i].order);
                EXPECT_EQ(x[t].input_frames[i].pixel_viewport, y[t].input_frames[i].pixel_viewport);
            }
        }
    }
}

// ---- following the frames -------------------------------------------------

// Runs a plan on framebuffers that hold, per pixel, the data ranges merged
// into it: clear empties, draw adds its range, readback copies, a tile input
// replaces and a depth or alpha input adds. Each channel runs its tasks in
// order and an assemble waits for its inputs' readbacks, as workers do.
class FrameFollower {
public:
    using Pixel = std::vector<Range>;

    explicit FrameFollower(const FramePlan& plan) : plan_(plan) {
        for (const ChannelPlan& channel : plan.channels) {
            const PixelViewport& size = channel.window_size;
            buffers_[channel.channel] = {size, std::vector<Pixel>(size_t(size.w) * size.h)};
        }
    }

    // False when some assemble waits for a frame no task reads back.
    bool run() {
        std::vector<std::size_t> next(plan_.channels.size());
        for (bool progress = true; progress;) {
            progress = false;
            for (std::size_t c = 0; c < plan_.channels.size(); ++c) {
                const ChannelPlan& channel = plan_.channels[c];
                while (next[c] < channel.tasks.size() && ready(channel.tasks[next[c]])) {
                    execute(channel.channel, channel.tasks[next[c]++]);
                    progress = true;
                }
            }
        }
        for (std::size_t c = 0; c < plan_.channels.size(); ++c) {
            if (next[c] < plan_.channels[c].tasks.size()) return false;
        }
        return true;
    }

    const Pixel& pixel(const std::string& channel, int x, int y) const {
        const Buffer& buffer = buffers_.at(channel);
        return buffer.pixels[static_cast<std::size_t>(y * buffer.size.w + x)];
    }

private:
    struct Buffer {
        PixelViewport size;
        std::vector<Pixel> pixels;
    };
    struct Image {
        PixelViewport region;
        std::vector<Pixel> pixels;
    };

    bool ready(const PlanTask& task) const {
        return std::all_of(
            task.input_frames.begin(), task.input_frames.end(),
            [this](const FrameInput& input) { return frames_.contains(input.name); });
    }

    Pixel& at(const std::string& channel, int x, int y) {
        Buffer& buffer = buffers_.at(channel);
        return buffer.pixels[static_cast<std::size_t>(y * buffer.size.w + x)];
    }

    void execute(const std::string& channel, const PlanTask& task) {
        const PixelViewport& r = task.pixel_viewport;
        if (task.kind == TaskKind::clear || task.kind == TaskKind::draw) {
            for (int y = r.y; y < r.y + r.h; ++y) {
                for (int x = r.x; x < r.x + r.w; ++x) {
                    Pixel& pixel = at(channel, x, y);
                    if (task.kind == TaskKind::clear) pixel.clear();
                    if (task.kind == TaskKind::draw) pixel.push_back(task.range);
                }
            }
        } else if (task.kind == TaskKind::readback) {
            Image image{r, {}};
            for (int y = r.y; y < r.y + r.h; ++y) {
                for (int x = r.x; x < r.x + r.w; ++x) image.pixels.push_back(at(channel, x, y));
            }
            frames_[task.output_frame] = std::move(image);
        } else {
            for (const FrameInput& input : task.input_frames) {
                const Image& image = frames_.at(input.name);
                const PixelViewport& to = input.pixel_viewport;
                ASSERT_EQ(to.w, image.region.w) << input.name;
                ASSERT_EQ(to.h, image.region.h) << input.name;
                std::size_t i = 0;
                for (int y = to.y; y < to.y + to.h; ++y) {
                    for (int x = to.x; x < to.x + to.w; ++x) {
                        Pixel& pixel = at(channel, x, y);
                        const Pixel& sent = image.pixels[i++];
                        if (input.op == CompositeOp::tile) pixel.clear();
                        pixel.insert(pixel.end(), sent.begin(), sent.end());
                    }
                }
            }
        }
    }

    const FramePlan& plan_;
    std::map<std::string, Buffer> buffers_;
    std::map<std::string, Image> frames_;
};

// Every pixel of the destination holds ranges that meet end to start from 0
// to 1: each data range composited exactly once. Ranges compose by the same
// arithmetic on both sides of an edge, so neighbours meet bit for bit.
void expect_every_range_once(const FramePlan& plan) {
    FrameFollower follower(plan);
    ASSERT_TRUE(follower.run()) << "an assemble waits for a frame nobody reads back";
    const Destination& destination = plan.destinations.at(0);
    const PixelViewport& d = destination.pixel_viewport;
    for (int y = d.y; y < d.y + d.h; ++y) {
        for (int x = d.x; x < d.x + d.w; ++x) {
            auto ranges = follower.pixel(destination.channel, x, y);
            std::sort(ranges.begin(), ranges.end(),
                      [](const Range& a, const Range& b) { return a.start < b.start; });
            const std::string where = "pixel " + std::to_string(x) + "," + std::to_string(y);
            ASSERT_FALSE(ranges.empty()) << where;
            ASSERT_EQ(ranges.front().start, 0) << where;
            ASSERT_EQ(ranges.back().end, 1) << where;
            for (std::size_t i = 1; i < ranges.size(); ++i) {
                ASSERT_EQ(ranges[i - 1].end, ranges[i].start) << where;
            }
        }
    }
}

void expect_one_producer_per_input(const FramePlan& plan) {
    std::map<std::string, std::vector<std::pair<std::string, const PlanTask*>>> readbacks;
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            if (task.kind == TaskKind::readback) {
                readbacks[task.output_frame].push_back({channel.channel, &task});
            }
        }
    }
    std::set<std::string> consumed;
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            for (const FrameInput& input : task.input_frames) {
                const auto& producers = readbacks[input.name];
                ASSERT_EQ(producers.size(), 1u) << input.name;
                EXPECT_EQ(producers[0].first, input.from_channel) << input.name;
                EXPECT_EQ(producers[0].second->destination_viewport, input.destination_viewport)
                    << input.name;
                EXPECT_TRUE(consumed.insert(input.name).second) << input.name << " taken twice";
            }
        }
    }
    for (const auto& [name, producers] : readbacks) {
        EXPECT_TRUE(consumed.contains(name)) << name << " is read back for nobody";
    }
}

std::vector<const PlanTask*> tasks_of(const FramePlan& plan, const std::string& channel,
                                      TaskKind kind) {
    std::vector<const PlanTask*> out;
    for (const ChannelPlan& c : plan.channels) {
        if (c.channel != channel) continue;
        for (const PlanTask& task : c.tasks) {
            if (task.kind == kind) out.push_back(&task);
        }
    }
    return out;
}

std::string channel_of_child(int child, bool destination_draws) {
    return "channel" + std::to_string(destination_draws ? child + 1 : child + 2);
}

// ---- the shorthand against Equalizer's own config -------------------------

TEST(BinarySwap, FourChildrenPlanWhatEqualizers4WindowDBbsConfigSpellsOut) {
    expect_same_tasks_but_frame_names(plan(std::string(equalizer_resources) + equalizer_shorthand),
                                      plan(std::string(equalizer_resources) + equalizer_compound));
}

TEST(BinarySwap, FourChildrenOnAnOddWindowPlanWhatEqualizersConfigSpellsOut) {
    const PixelViewport window{0, 0, 641, 479};
    expect_same_tasks_but_frame_names(
        plan(std::string(equalizer_resources) + equalizer_shorthand, window),
        plan(std::string(equalizer_resources) + equalizer_compound, window));
}

// ---- 1, 2, 3, 5, 7, 8 children ---------------------------------------------

struct Children {
    int n;
    bool destination_draws;
};

void PrintTo(const Children& children, std::ostream* out) {
    *out << children.n << " children, destination "
         << (children.destination_draws ? "draws" : "composites");
}

class BinarySwapChildren : public ::testing::TestWithParam<Children> {
protected:
    int n() const { return GetParam().n; }
    bool destination_draws() const { return GetParam().destination_draws; }
    FramePlan planned() const { return plan(shorthand(n(), destination_draws()), odd_window); }
    int active() const { return static_cast<int>(std::bit_floor(static_cast<unsigned>(n()))); }
    int folded() const { return n() - active(); }
    bool is_folded(int child) const { return child < 2 * folded() && child % 2 == 1; }
};

TEST_P(BinarySwapChildren, EveryInputFrameHasOneProducer) {
    expect_one_producer_per_input(planned());
}

TEST_P(BinarySwapChildren, EveryDestinationPixelCompositesEveryRangeOnce) {
    expect_every_range_once(planned());
}

TEST_P(BinarySwapChildren, EveryDestinationPixelGetsOneFinishedTile) {
    const FramePlan p = planned();
    const PixelViewport& d = p.destinations.at(0).size;
    std::vector<int> tiles(static_cast<std::size_t>(d.w * d.h));
    std::set<std::string> senders;
    for (const PlanTask* task : tasks_of(p, "channel1", TaskKind::assemble)) {
        for (const FrameInput& input : task->input_frames) {
            if (input.op != CompositeOp::tile) continue;
            EXPECT_TRUE(senders.insert(input.from_channel).second) << input.from_channel;
            const PixelViewport& r = input.destination_viewport;
            for (int y = r.y; y < r.y + r.h; ++y) {
                for (int x = r.x; x < r.x + r.w; ++x)
                    ++tiles[static_cast<std::size_t>(y * d.w + x)];
            }
        }
    }
    // A destination that draws keeps its own finished tile in place.
    const int kept = destination_draws() ? 1 : 0;
    EXPECT_EQ(static_cast<int>(senders.size()), active() - kept);
    EXPECT_EQ(std::count_if(tiles.begin(), tiles.end(), [](int t) { return t > 1; }), 0);
    // What no tile covers is the band the destination holds: whole rows, one run of them.
    std::vector<int> open_rows;
    for (int y = 0; y < d.h; ++y) {
        const auto row = tiles.begin() + y * d.w;
        const auto uncovered = std::count(row, row + d.w, 0);
        if (uncovered == 0) continue;
        EXPECT_EQ(uncovered, d.w) << "row " << y;
        open_rows.push_back(y);
    }
    if (destination_draws()) {
        ASSERT_FALSE(open_rows.empty());
        EXPECT_EQ(open_rows.back() - open_rows.front() + 1, static_cast<int>(open_rows.size()));
    } else {
        EXPECT_TRUE(open_rows.empty());
    }
}

TEST_P(BinarySwapChildren, EachRoundSendsHalfOfTheRegionTheChildHolds) {
    const FramePlan p = planned();
    const PixelViewport whole = p.destinations.at(0).size;
    const int rounds = std::countr_zero(static_cast<unsigned>(active()));
    for (int child = 0; child < n(); ++child) {
        if (is_folded(child)) continue;
        const std::string channel = channel_of_child(child, destination_draws());
        SCOPED_TRACE(channel);
        PixelViewport held = whole;
        int halves = 0;
        for (const PlanTask* readback : tasks_of(p, channel, TaskKind::readback)) {
            const PixelViewport& sent = readback->destination_viewport;
            if (readback->buffers == BufferMask(Buffer::color)) {
                // The finished tile: what is left after the last round.
                EXPECT_EQ(sent, held);
                continue;
            }
            ++halves;
            EXPECT_TRUE(readback->buffers.has(Buffer::depth));
            EXPECT_EQ(sent.x, held.x);
            EXPECT_EQ(sent.w, held.w);
            // An odd number of rows splits one row apart.
            EXPECT_LE(std::abs(2 * sent.h - held.h), 1) << sent.h << " of " << held.h;
            const bool bottom = sent.y == held.y;
            const bool top = sent.y + sent.h == held.y + held.h;
            ASSERT_TRUE(bottom != top) << "sent rows " << sent.y << "+" << sent.h;
            held = bottom ? PixelViewport{held.x, held.y + sent.h, held.w, held.h - sent.h}
                          : PixelViewport{held.x, held.y, held.w, held.h - sent.h};
        }
        EXPECT_EQ(halves, rounds);
    }
}

TEST_P(BinarySwapChildren, FoldedChildrenSendTheirWholeImageOnce) {
    const FramePlan p = planned();
    for (int child = 0; child < n(); ++child) {
        if (!is_folded(child)) continue;
        const std::string channel = channel_of_child(child, destination_draws());
        const auto readbacks = tasks_of(p, channel, TaskKind::readback);
        ASSERT_EQ(readbacks.size(), 1u) << channel;
        EXPECT_EQ(readbacks[0]->destination_viewport, p.destinations.at(0).size);
        EXPECT_EQ(readbacks[0]->buffers, BufferMask(Buffer::color) | Buffer::depth);
        EXPECT_TRUE(tasks_of(p, channel, TaskKind::assemble).empty()) << channel;
    }
}

std::string name_children(const ::testing::TestParamInfo<Children>& info) {
    return std::to_string(info.param.n) +
           (info.param.destination_draws ? "DestinationDraws" : "DestinationComposites");
}

INSTANTIATE_TEST_SUITE_P(Counts, BinarySwapChildren,
                         ::testing::Values(Children{1, true}, Children{2, true}, Children{3, true},
                                           Children{5, true}, Children{7, true}, Children{8, true},
                                           Children{1, false}, Children{2, false},
                                           Children{3, false}, Children{5, false},
                                           Children{7, false}, Children{8, false}),
                         name_children);

// ---- one child, paths, nesting, refusals -------------------------------

TEST(BinarySwap, OneChildOnTheDestinationIsAPlainCompound) {
    const std::string plain = resources(1) +
                              "compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]\n"
                              "compound { range [ 0 1 ] } } } }\n";
    expect_same_tasks_but_frame_names(plan(shorthand(1), odd_window), plan(plain, odd_window));
}

TEST(BinarySwap, LoadEqualizedRangesSwapAsWrittenOnes) {
    const std::string equalized = resources(4) + R"(
        compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]
            load_equalizer { mode DB } compositing binary_swap
            compound {} compound { channel "channel2" }
            compound { channel "channel3" } compound { channel "channel4" } } } })";
    const std::string written = resources(4) + R"(
        compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ] compositing binary_swap
            compound { range [ 0 .1 ] } compound { channel "channel2" range [ .1 .5 ] }
            compound { channel "channel3" range [ .5 .6 ] }
            compound { channel "channel4" range [ .6 1 ] } } } })";
    PlanRequest request;
    request.window = odd_window;
    request.splits["0"].ranges = {{0, .1}, {.1, .5}, {.5, .6}, {.6, 1}};
    const FramePlan p = plan_frame(parse_config(equalized, "lb.eqc"), request);
    expect_same_tasks_but_frame_names(p, plan(written, odd_window));
    expect_every_range_once(p);
}

TEST(BinarySwap, TasksKeepTheConfigsCompoundPaths) {
    std::set<std::string> paths;
    for (const ChannelPlan& c : plan(shorthand(3), odd_window).channels) {
        for (const PlanTask& task : c.tasks) paths.insert(task.compound);
    }
    EXPECT_THAT(paths, ElementsAre("0", "0/0", "0/1", "0/2"));
}

TEST(BinarySwap, NestedInADirectSendChildRoutesEveryRangeOnce) {
    const std::string text = resources(4) + R"(
        compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ] compositing direct_send
            compound { range [ 0 .5 ] }
            compound { channel "channel2" range [ .5 1 ] compositing binary_swap
                compound { range [ 0 .25 ] }
                compound { channel "channel3" range [ .25 .5 ] }
                compound { channel "channel4" range [ .5 1 ] } } } } })";
    const FramePlan p = plan(text, odd_window);
    expect_one_producer_per_input(p);
    expect_every_range_once(p);
    std::set<std::string> paths;
    for (const ChannelPlan& c : p.channels) {
        for (const PlanTask& task : c.tasks) paths.insert(task.compound);
    }
    EXPECT_THAT(paths, ElementsAre("0", "0/0", "0/1", "0/1/0", "0/1/1", "0/1/2"));
}

TEST(BinarySwap, DirectSendNestedInAChildRoutesEveryRangeOnce) {
    const std::string text = resources(4) + R"(
        compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ] compositing binary_swap
            compound { range [ 0 .5 ] }
            compound { channel "channel2" range [ .5 1 ] compositing direct_send
                compound { range [ 0 .5 ] }
                compound { channel "channel3" range [ .5 .75 ] }
                compound { channel "channel4" range [ .75 1 ] } } } } })";
    const FramePlan p = plan(text, odd_window);
    expect_one_producer_per_input(p);
    expect_every_range_once(p);
}

TEST(BinarySwap, ColorOnlyFramesBlend) {
    std::string text = shorthand(4);
    text.replace(text.find("buffer [ COLOR DEPTH ]"), 22, "buffer [ COLOR ]");
    const FramePlan p = plan(text, odd_window);
    std::set<CompositeOp> ops;
    for (const ChannelPlan& c : p.channels) {
        for (const PlanTask& task : c.tasks) {
            for (const FrameInput& input : task.input_frames) ops.insert(input.op);
        }
    }
    EXPECT_THAT(ops, ElementsAre(CompositeOp::tile, CompositeOp::alpha));
    expect_every_range_once(p);
}

TEST(BinarySwap, NoChildrenIsRefused) {
    const std::string text =
        resources(1) + "compound { channel ( segment 0 view 0 ) compositing binary_swap } } }";
    try {
        plan(text);
        FAIL() << "expected ConfigError";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), ::testing::HasSubstr("binary_swap needs child compounds"));
    }
}

TEST(BinarySwap, TwoChildrenOnOneChannelAreRefused) {
    const std::string text = resources(2) +
                             R"(compound { channel ( segment 0 view 0 ) compositing binary_swap
                                compound { channel "channel2" range [ 0 .5 ] }
                                compound { channel "channel2" range [ .5 1 ] } } } })";
    try {
        plan(text);
        FAIL() << "expected ConfigError";
    } catch (const ConfigError& error) {
        EXPECT_THAT(error.what(), ::testing::HasSubstr("children 0 and 1 share one"));
    }
}

TEST(BinarySwap, ViewportOnAChildIsUnsupported) {
    const std::string text = resources(2) +
                             R"(compound { channel ( segment 0 view 0 ) compositing binary_swap
                                compound { range [ 0 .5 ] }
                                compound { channel "channel2" viewport [ 0 0 .5 1 ]
                                           range [ .5 1 ] } } } })";
    try {
        plan(text);
        FAIL() << "expected UnsupportedError";
    } catch (const UnsupportedError& error) {
        EXPECT_EQ(error.attribute(), "viewport on a child of compositing binary_swap");
    }
}

}  // namespace
}  // namespace tessera::core
