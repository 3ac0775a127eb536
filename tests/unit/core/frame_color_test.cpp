// The color formats the planner picks: frames that blend travel in floats,
// and so do the windows that draw and blend them; tiles and depth frames
// keep the window's own planes, which a window's `planes_color` sets.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "compositing_plans.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/frame_plan_proto.hpp"
#include "tessera/core/frame_plan_text.hpp"

namespace tessera::core {
namespace {

using compositing_plans::plan;
using compositing_plans::range;
using compositing_plans::resources;
using ::testing::HasSubstr;

// n children on channel1..channel<n> under `compositing` (none for the
// plain Equalizer form), their frames carrying `buffers`.
std::string db(int n, const std::string& buffers, const std::string& compositing = "") {
    std::string text =
        resources(n) + "compound { channel ( segment 0 view 0 ) buffer [ " + buffers + " ]\n";
    if (!compositing.empty()) text += "compositing " + compositing + "\n";
    for (int i = 0; i < n; ++i) {
        text += "compound { ";
        if (i > 0) text += "channel \"channel" + std::to_string(i + 1) + "\" ";
        text += range(i, n);
        if (compositing.empty() && i > 0) {
            text += " outputframe { name \"slab" + std::to_string(i) + "\" }";
        }
        text += " }\n";
    }
    if (compositing.empty()) {
        for (int i = 1; i < n; ++i)
            text += "inputframe { name \"slab" + std::to_string(i) + "\" }\n";
    }
    return text + "} } }\n";
}

// Every readback and input of the plan, and every channel's planes.
struct Formats {
    std::vector<ColorFormat> readbacks, inputs, planes;
    std::vector<ColorFormat> blended, tiles;  // inputs by how they composite
};

Formats formats_of(const FramePlan& p) {
    Formats f;
    for (const ChannelPlan& c : p.channels) {
        f.planes.push_back(c.planes_color);
        for (const PlanTask& t : c.tasks) {
            if (t.kind == TaskKind::readback) f.readbacks.push_back(t.color_format);
            for (const FrameInput& in : t.input_frames) {
                f.inputs.push_back(in.color_format);
                (in.op == CompositeOp::alpha ? f.blended : f.tiles).push_back(in.color_format);
            }
        }
    }
    return f;
}

void expect_all(const std::vector<ColorFormat>& formats, ColorFormat expected, const char* what) {
    ASSERT_FALSE(formats.empty()) << what;
    for (const ColorFormat f : formats) EXPECT_EQ(f, expected) << what << ": " << to_string(f);
}

TEST(FrameColor, SlabsThatBlendAreReadBackAndCarriedInHalfFloats) {
    const Formats f = formats_of(plan(db(4, "COLOR")));
    expect_all(f.readbacks, ColorFormat::rgba16f, "readbacks");
    expect_all(f.blended, ColorFormat::rgba16f, "inputs");
    // The destination's own slab blends from its window's planes.
    expect_all(f.planes, ColorFormat::rgba16f, "planes");
}

// Under a schedule every round's partial images blend in floats; the
// tiles gathered at the end were blended whole and are rounded once, as
// the one window's picture is.
TEST(FrameColor, ScheduledRoundsBlendInHalfFloatsAndGatherTilesInEightBits) {
    for (const std::string compositing : {"direct_send", "binary_swap", "radix_k 2"}) {
        SCOPED_TRACE(compositing);
        const FramePlan p = plan(db(4, "COLOR", compositing));
        const Formats f = formats_of(p);
        expect_all(f.blended, ColorFormat::rgba16f, "blended inputs");
        expect_all(f.tiles, ColorFormat::rgba8, "gathered tiles");
        expect_all(f.planes, ColorFormat::rgba16f, "planes");
        // Each readback in the format its consumer takes it in.
        for (const ChannelPlan& c : p.channels) {
            for (const PlanTask& t : c.tasks) {
                if (t.kind != TaskKind::readback) continue;
                for (const ChannelPlan& d : p.channels) {
                    for (const PlanTask& a : d.tasks) {
                        for (const FrameInput& in : a.input_frames) {
                            if (in.name == t.output_frame && in.from_channel == c.channel) {
                                EXPECT_EQ(in.color_format, t.color_format) << t.output_frame;
                            }
                        }
                    }
                }
            }
        }
    }
}

TEST(FrameColor, DepthFramesAndTilesKeepEightBits) {
    for (const std::string compositing : {"", "direct_send", "binary_swap"}) {
        SCOPED_TRACE(compositing.empty() ? "inputframes" : compositing);
        const Formats f = formats_of(plan(db(3, "COLOR DEPTH", compositing)));
        expect_all(f.readbacks, ColorFormat::rgba8, "readbacks");
        expect_all(f.inputs, ColorFormat::rgba8, "inputs");
        expect_all(f.planes, ColorFormat::rgba8, "planes");
    }
    const std::string two_d =
        resources(2) +
        "compound { channel ( segment 0 view 0 )\n"
        "compound { viewport [ 0 0 .5 1 ] }\n"
        "compound { channel \"channel2\" viewport [ .5 0 .5 1 ] outputframe { name \"t\" } }\n"
        "inputframe { name \"t\" } } } }\n";
    const Formats f = formats_of(plan(two_d));
    expect_all(f.readbacks, ColorFormat::rgba8, "readbacks");
    expect_all(f.planes, ColorFormat::rgba8, "planes");
}

// A window's Equalizer `planes_color` (float.eqc of the Equalizer corpus
// names RGBA16F and RGBA32F) is the least its frames keep.
std::string with_planes(const std::string& value) {
    std::string text = db(2, "COLOR DEPTH");
    const std::string window = "pipe { window { ";
    const auto second = text.find(window, text.find(window) + 1);
    return text.insert(second + window.size(), "attributes { planes_color " + value + " } ");
}

TEST(FrameColor, AWindowsPlanesColorAttributeSetsItsPlanesAndFrames) {
    for (const auto& [value, expected] :
         {std::pair{"RGBA32F", ColorFormat::rgba32f}, std::pair{"RGBA16F", ColorFormat::rgba16f},
          std::pair{"10", ColorFormat::rgba16f}, std::pair{"16", ColorFormat::rgba32f},
          std::pair{"8", ColorFormat::rgba8}, std::pair{"AUTO", ColorFormat::rgba8}}) {
        SCOPED_TRACE(value);
        const FramePlan p = plan(with_planes(value));
        const ChannelPlan& c2 = p.channels[1];
        ASSERT_EQ(c2.channel, "channel2");
        EXPECT_EQ(c2.planes_color, expected);
        for (const PlanTask& t : c2.tasks) {
            if (t.kind == TaskKind::readback) {
                EXPECT_EQ(t.color_format, expected);
            }
        }
        EXPECT_EQ(p.channels[0].planes_color, ColorFormat::rgba8);
        EXPECT_EQ(p.channels[0].tasks.back().input_frames.at(0).color_format, expected);
    }
}

TEST(FrameColor, AnUnknownPlanesColorIsRefusedWhereItStands) {
    try {
        plan(with_planes("RGBA12"));
        FAIL() << "planned";
    } catch (const ConfigError& e) {
        EXPECT_THAT(e.what(), HasSubstr("planes_color RGBA12"));
        EXPECT_THAT(e.what(), HasSubstr("RGBA16F"));
    }
}

TEST(FrameColor, FormatsTravelWithThePlanAndShowInItsText) {
    const FramePlan p = plan(db(3, "COLOR"));
    const FramePlan back = from_proto(to_proto(p, frame_consumers(p)));
    EXPECT_EQ(formats_of(back).readbacks, formats_of(p).readbacks);
    EXPECT_EQ(formats_of(back).inputs, formats_of(p).inputs);
    EXPECT_EQ(formats_of(back).planes, formats_of(p).planes);
    const std::string text = frame_plan_text(p);
    EXPECT_THAT(text, HasSubstr("planes rgba16f"));
    EXPECT_THAT(text, HasSubstr("\" rgba16f"));
}

TEST(FrameColor, AFormatThePlanMessageDoesNotKnowIsRefused) {
    const FramePlan p = plan(db(2, "COLOR"));
    v1::FramePlan message = to_proto(p, frame_consumers(p));
    message.mutable_channels(0)->set_planes_color(static_cast<v1::ColorFormat>(9));
    try {
        from_proto(message);
        FAIL() << "read";
    } catch (const PlanMessageError& e) {
        EXPECT_THAT(e.what(), HasSubstr("channels[0].planes_color: color format 9"));
    }
}

}  // namespace
}  // namespace tessera::core
