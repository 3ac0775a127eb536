#include "tessera/core/routing.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "tessera/core/frustum.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

constexpr BufferMask color_depth = BufferMask(Buffer::color) | Buffer::depth;

TEST(CompositeOp, SameRangeIsATile) {
    EXPECT_EQ(composite_op({0, 1}, {0, 1}, color_depth), CompositeOp::tile);
    EXPECT_EQ(composite_op({.2, .4}, {.2, .4}, Buffer::color), CompositeOp::tile);
}

TEST(CompositeOp, DifferentRangesMergeByDepthWhenTheFrameHasDepth) {
    EXPECT_EQ(composite_op({0, .5}, {0, 1}, color_depth), CompositeOp::depth);
}

TEST(CompositeOp, DifferentRangesBlendWhenTheFrameIsColorOnly) {
    EXPECT_EQ(composite_op({0, .5}, {0, 1}, Buffer::color), CompositeOp::alpha);
}

RoutedInput routed(const std::string& name, CompositeOp op, Range range) {
    RoutedInput r;
    r.input.name = name;
    r.input.op = op;
    r.range = range;
    return r;
}

TEST(OrderInputs, TilesAndDepthKeepTheConfigOrder) {
    const auto ordered = order_inputs(
        {routed("b", CompositeOp::depth, {.5, 1}), routed("a", CompositeOp::tile, {0, 1})}, {},
        {0, 0, 0});
    ASSERT_EQ(ordered.size(), 2u);
    EXPECT_EQ(ordered[0].name, "b");
    EXPECT_EQ(ordered[0].order, 0);
    EXPECT_EQ(ordered[1].name, "a");
    EXPECT_EQ(ordered[1].order, 1);
}

TEST(OrderInputs, AlphaGoesBackToFrontAlongTheDataAxisAfterTheOthers) {
    const DataLayout data{{0, 0, 0}, {10, 1, 1}, Axis::x};
    std::vector<RoutedInput> inputs = {routed("near", CompositeOp::alpha, {0, .25}),
                                       routed("far", CompositeOp::alpha, {.75, 1}),
                                       routed("tile", CompositeOp::tile, {0, 1}),
                                       routed("middle", CompositeOp::alpha, {.25, .75})};
    const auto ordered = order_inputs(inputs, data, {-5, .5, .5});
    std::vector<std::string> names;
    for (const FrameInput& input : ordered) names.push_back(input.name);
    EXPECT_THAT(names, ::testing::ElementsAre("tile", "far", "middle", "near"));
    for (std::size_t i = 0; i < ordered.size(); ++i)
        EXPECT_EQ(ordered[i].order, static_cast<int>(i));
}

TEST(OrderInputs, EyeInsideTheDataDrawsItsOwnSlabLast) {
    const DataLayout data{{0, 0, 0}, {1, 1, 3}, Axis::z};
    const auto ordered = order_inputs({routed("z0", CompositeOp::alpha, {0, 1.0 / 3}),
                                       routed("z1", CompositeOp::alpha, {1.0 / 3, 2.0 / 3}),
                                       routed("z2", CompositeOp::alpha, {2.0 / 3, 1})},
                                      data, {.5, .5, 1.4});
    EXPECT_EQ(ordered.back().name, "z1");
}

// ---- routing over random compound trees ----------------------------------

// A random tree of 2D and DB splits, seeded. A child either stays on its
// parent's channel (its pixels stay in place) or takes a channel of its own
// and sends its output frame to the parent, so no two compounds on
// different branches share pixels.
struct TreeBuilder {
    std::mt19937 rng;
    bool eyes = false;  // also restrict random children to one eye
    int channels = 1;
    int frames = 0;

    int pick(int low, int high) { return std::uniform_int_distribution<int>(low, high)(rng); }

    std::vector<double> cuts(int n) {
        std::vector<int> grid;
        while (static_cast<int>(grid.size()) < n - 1) {
            const int cut = pick(1, 99);
            if (std::find(grid.begin(), grid.end(), cut) == grid.end()) grid.push_back(cut);
        }
        std::sort(grid.begin(), grid.end());
        std::vector<double> edges{0};
        for (const int cut : grid) edges.push_back(cut / 100.0);
        edges.push_back(1);
        return edges;
    }

    void grow(Compound& compound, const std::string& channel, int depth) {
        if (depth == 0 || pick(0, 3) == 0) return;
        const int n = pick(2, 4);
        const int kind = pick(0, 2);  // 0: columns, 1: rows, 2: ranges
        const auto edges = cuts(n);
        for (int i = 0; i < n; ++i) {
            Compound child;
            const double start = edges[static_cast<std::size_t>(i)];
            const double size = edges[static_cast<std::size_t>(i) + 1] - start;
            if (kind == 0) child.viewport = Viewport{start, 0, size, 1};
            if (kind == 1) child.viewport = Viewport{0, start, 1, size};
            if (kind == 2) child.range = Range{start, edges[static_cast<std::size_t>(i) + 1]};
            if (eyes && pick(0, 2) == 0) child.eyes = pick(0, 1) ? Eye::left : Eye::right;
            std::string own = channel;
            if (pick(0, 2) != 0) {
                own = "c" + std::to_string(channels++);
                child.channel = own;
                Frame output;
                output.name = "f" + std::to_string(frames++);
                child.output_frames.push_back(output);
                Frame input;
                input.name = output.name;
                compound.input_frames.push_back(input);
            }
            grow(child, own, depth - 1);
            compound.children.push_back(std::move(child));
        }
    }
};

// With `stereo`, the root shows a stereo view of a canvas segment on c0.
Config random_config(unsigned seed, bool stereo = false) {
    TreeBuilder builder{std::mt19937(seed), stereo};
    Compound root;
    root.channel = std::string("c0");
    if (stereo) root.channel = ViewSegmentRef{};
    root.buffers = BufferMask(Buffer::color) | Buffer::depth;
    builder.grow(root, "c0", 4);
    Config config;
    Node node;
    node.name = "node";
    Pipe pipe;
    for (int i = 0; i < builder.channels; ++i) {
        Window window;
        window.name = "w" + std::to_string(i);
        Channel channel;
        channel.name = "c" + std::to_string(i);
        window.channels.push_back(channel);
        pipe.windows.push_back(window);
    }
    node.pipes.push_back(pipe);
    config.nodes.push_back(node);
    config.compounds.push_back(root);
    if (stereo) {
        Layout layout;
        View view;
        view.mode = View::Mode::stereo;
        layout.views.push_back(view);
        config.layouts.push_back(layout);
        Canvas canvas;
        canvas.layouts.push_back(Ref{0});
        canvas.frustum = Wall{};
        Segment segment;
        segment.channel = Ref{std::string("c0")};
        canvas.segments.push_back(segment);
        config.canvases.push_back(canvas);
    }
    return config;
}

using FrameKey = std::tuple<std::string, Eye>;

class RandomTrees : public ::testing::TestWithParam<unsigned> {};

void expect_complete_routing(const FramePlan& plan) {
    std::map<FrameKey, std::vector<std::string>> producers;
    std::map<FrameKey, int> consumers;
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            if (task.kind == TaskKind::readback) {
                producers[{task.output_frame, task.eye}].push_back(channel.channel);
            }
            for (const FrameInput& input : task.input_frames) {
                ++consumers[{input.name, task.eye}];
            }
        }
    }
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            for (const FrameInput& input : task.input_frames) {
                const auto& from = producers[{input.name, task.eye}];
                ASSERT_EQ(from.size(), 1u) << input.name;
                EXPECT_EQ(from[0], input.from_channel);
            }
        }
    }
    for (const auto& [key, from] : producers) {
        EXPECT_EQ(consumers[key], 1) << std::get<0>(key) << " is read back for nobody";
    }
}

TEST_P(RandomTrees, EveryInputHasOneProducerAndEveryReadbackAConsumer) {
    PlanRequest request;
    request.window = PixelViewport{0, 0, 61, 47};
    expect_complete_routing(plan_frame(random_config(GetParam()), request));
}

TEST_P(RandomTrees, EyePassesRouteFramesWithinTheirEye) {
    PlanRequest request;
    request.window = PixelViewport{0, 0, 61, 47};
    const FramePlan plan = plan_frame(random_config(GetParam(), true), request);
    expect_complete_routing(plan);
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) EXPECT_NE(task.eye, Eye::cyclop);
    }
}

TEST_P(RandomTrees, DrawnTilesCoverTheDestinationOnceForEveryDataRange) {
    PlanRequest request;
    request.window = PixelViewport{0, 0, 61, 47};
    const FramePlan plan = plan_frame(random_config(GetParam()), request);
    std::vector<std::vector<Range>> per_pixel(61 * 47);
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            if (task.kind != TaskKind::draw) continue;
            const PixelViewport& tile = task.destination_viewport;
            for (int y = tile.y; y < tile.y + tile.h; ++y) {
                for (int x = tile.x; x < tile.x + tile.w; ++x) {
                    per_pixel[static_cast<std::size_t>(y * 61 + x)].push_back(task.range);
                }
            }
        }
    }
    for (std::size_t pixel = 0; pixel < per_pixel.size(); ++pixel) {
        auto& ranges = per_pixel[pixel];
        std::sort(ranges.begin(), ranges.end(),
                  [](const Range& a, const Range& b) { return a.start < b.start; });
        ASSERT_FALSE(ranges.empty()) << "pixel " << pixel << " is drawn by nobody";
        // Ranges compose by the same arithmetic on both sides of a cut, so
        // neighbouring ranges meet bit for bit: no tolerance.
        EXPECT_EQ(ranges.front().start, 0) << "pixel " << pixel;
        EXPECT_EQ(ranges.back().end, 1) << "pixel " << pixel;
        for (std::size_t i = 1; i < ranges.size(); ++i) {
            ASSERT_EQ(ranges[i - 1].end, ranges[i].start) << "pixel " << pixel;
        }
    }
}

TEST_P(RandomTrees, EveryFrustumIsTheSubRectangleOfItsTile) {
    PlanRequest request;
    request.window = PixelViewport{0, 0, 61, 47};
    const FramePlan plan = plan_frame(random_config(GetParam()), request);
    // The generated config has no wall: Equalizer's default one, seen from
    // the untracked cyclop eye.
    const PlanFrustum whole = eye_frustum(Wall{}, {0, 0, 0}, request.near, request.far).frustum;
    for (const ChannelPlan& channel : plan.channels) {
        for (const PlanTask& task : channel.tasks) {
            EXPECT_EQ(task.frustum, sub_frustum(whole, *request.window, task.destination_viewport));
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Seeded, RandomTrees, ::testing::Range(1u, 41u));

}  // namespace
}  // namespace tessera::core
