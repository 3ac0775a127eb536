// What the tests of the compositing rewrite share: configs of n children
// under one schedule, and a follower that runs a plan's frames on
// framebuffers of data ranges, as the workers run them on pixels.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core::compositing_plans {

// `nodes` nodes with one 640x480 channel each, channel1 showing the canvas.
inline std::string resources(int nodes) {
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
inline std::string range(int i, int n) {
    const auto edge = [n](int k) {
        if (k == 0) return std::string("0");
        if (k == n) return std::string("1");
        return std::to_string(static_cast<double>(k) / n);
    };
    return "range [ " + edge(i) + " " + edge(i + 1) + " ]";
}

// n children on channel2.. channel<n+1>, or, with `destination_draws`,
// child 0 on the destination channel1 and child i on channel<i+1>, under
// `compositing` (the attribute's value, "radix_k 3" included).
inline std::string shorthand(const std::string& compositing, int n, bool destination_draws = true) {
    std::string text = resources(n + 1) +
                       "compound { channel ( segment 0 view 0 ) buffer [ COLOR DEPTH ]\n"
                       "compositing " +
                       compositing + "\n";
    for (int i = 0; i < n; ++i) {
        const int channel = destination_draws ? i + 1 : i + 2;
        text += "compound { ";
        if (channel != 1) text += "channel \"channel" + std::to_string(channel) + "\" ";
        text += range(i, n) + " }\n";
    }
    return text + "} } }\n";
}

inline FramePlan plan(const std::string& text, std::optional<PixelViewport> window = std::nullopt) {
    PlanRequest request;
    request.window = window;
    return plan_frame(parse_config(text, "compositing.eqc"), request);
}

// An odd size, so that no round halves its rows evenly all the way down.
inline const PixelViewport odd_window{0, 0, 61, 37};

// Whether two plans must name their frames alike: an explicit form that
// has its rounds as compounds of the config may name them otherwise.
enum class FrameNames { compared, ignored };

inline void expect_same_tasks(const FramePlan& a, const FramePlan& b, FrameNames names) {
    ASSERT_EQ(a.channels.size(), b.channels.size());
    const bool named = names == FrameNames::compared;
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
            EXPECT_EQ(x[t].view_matrix, y[t].view_matrix);
            EXPECT_EQ(x[t].range, y[t].range);
            EXPECT_EQ(x[t].eye, y[t].eye);
            EXPECT_EQ(x[t].buffers, y[t].buffers);
            if (named) EXPECT_EQ(x[t].output_frame, y[t].output_frame);
            ASSERT_EQ(x[t].input_frames.size(), y[t].input_frames.size());
            for (std::size_t i = 0; i < x[t].input_frames.size(); ++i) {
                if (named) EXPECT_EQ(x[t].input_frames[i].name, y[t].input_frames[i].name);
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
inline void expect_every_range_once(const FramePlan& plan) {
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

inline void expect_one_producer_per_input(const FramePlan& plan) {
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

inline std::vector<const PlanTask*> tasks_of(const FramePlan& plan, const std::string& channel,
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

inline std::string channel_of_child(int child, bool destination_draws) {
    return "channel" + std::to_string(destination_draws ? child + 1 : child + 2);
}

}  // namespace tessera::core::compositing_plans
