// Equalizer's stereo attributes: `stereo_mode ANAGLYPH` on a destination
// that shows both eyes makes its plan show them as one image through the
// anaglyph masks; no mode, AUTO or PASSIVE keep one image per eye; QUAD is
// refused by name, as is any value Equalizer does not have.
#include "stereo_mode.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tessera/core/config_error.hpp"
#include "tessera/core/frame_plan_json.hpp"
#include "tessera/core/frame_plan_proto.hpp"
#include "tessera/core/frame_plan_text.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

using ::testing::HasSubstr;

// The paper's stereo form in a STEREO view: channel2 draws the left eye
// and sends it, the destination draws the right one. `mode` is the view's,
// `attributes` go on the destination compound, `child` on its left-eye
// compound.
std::string config(const std::string& attributes, const std::string& mode = "STEREO",
                   const std::string& child = "") {
    return R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe {
    window { viewport [ 0 0 320 240 ] channel { name "channel1" } }
    window { viewport [ 0 0 320 240 ] channel { name "channel2" } } } }
  observer {}
  layout { view { mode )" +
           mode + R"( observer 0 } }
  canvas { layout 0 wall {} segment { channel "channel1" } }
  compound { channel ( segment 0 view 0 )
    )" + attributes +
           R"(
    compound { eye [ LEFT ] )" +
           child + R"(
      compound { channel "channel2" outputframe {} }
      inputframe { name "frame.channel2" } }
    compound { eye [ RIGHT ] } } } }
)";
}

FramePlan plan(const std::string& text) { return plan_frame(parse_config(text, "stereo.eqc"), {}); }

TEST(StereoMode, AnaglyphOnAStereoDestinationShowsBothEyesThroughEqualizersDefaultMasks) {
    const FramePlan p = plan(config("attributes { stereo_mode ANAGLYPH }"));
    ASSERT_EQ(p.destinations.size(), 1u);
    ASSERT_TRUE(p.destinations[0].anaglyph);
    EXPECT_EQ(p.destinations[0].anaglyph->left, (ColorMask{true, false, false}));
    EXPECT_EQ(p.destinations[0].anaglyph->right, (ColorMask{false, true, true}));
    EXPECT_TRUE(p.destinations[0].eyes.has(Eye::left));
    EXPECT_TRUE(p.destinations[0].eyes.has(Eye::right));
}

TEST(StereoMode, TheMasksAreTheOnesTheAttributesName) {
    const FramePlan p =
        plan(config("attributes { stereo_mode ANAGLYPH stereo_anaglyph_left_mask [ RED GREEN ] "
                    "stereo_anaglyph_right_mask [ BLUE ] }"));
    ASSERT_TRUE(p.destinations[0].anaglyph);
    EXPECT_EQ(p.destinations[0].anaglyph->left, (ColorMask{true, true, false}));
    EXPECT_EQ(p.destinations[0].anaglyph->right, (ColorMask{false, false, true}));
}

// Masks alone do not ask for an anaglyph (Equalizer reads them only in
// that mode), nor does a mode that keeps one image per eye.
TEST(StereoMode, OtherModesAndMasksAloneKeepOneImagePerEye) {
    for (const std::string attributes :
         {std::string(), std::string("attributes { stereo_mode PASSIVE }"),
          std::string("attributes { stereo_mode AUTO }"),
          std::string("attributes { stereo_anaglyph_left_mask [ RED GREEN BLUE ] }")}) {
        SCOPED_TRACE(attributes);
        const FramePlan p = plan(config(attributes));
        EXPECT_FALSE(p.destinations[0].anaglyph);
    }
}

// A MONO view shows the cyclop eye alone whatever the mode: no eyes to mix.
TEST(StereoMode, AMonoDestinationHasNoAnaglyph) {
    const FramePlan p = plan_frame(parse_config(R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window { viewport [ 0 0 320 240 ] channel { name "channel1" } } } }
  observer {}
  layout { view { mode MONO observer 0 } }
  canvas { layout 0 wall {} segment { channel "channel1" } }
  compound { channel ( segment 0 view 0 ) attributes { stereo_mode ANAGLYPH } } } }
)",
                                                "mono.eqc"),
                                   {});
    ASSERT_EQ(p.destinations.size(), 1u);
    EXPECT_FALSE(p.destinations[0].anaglyph);
}

TEST(StereoMode, QuadBufferedStereoIsRefusedByName) {
    try {
        plan(config("attributes { stereo_mode QUAD }"));
        FAIL() << "QUAD planned";
    } catch (const UnsupportedError& e) {
        EXPECT_THAT(e.what(), HasSubstr("stereo_mode QUAD"));
        EXPECT_THAT(e.what(), HasSubstr("left and right back buffers"));
    }
}

TEST(StereoMode, ValuesEqualizerDoesNotHaveAreConfigErrors) {
    for (const auto& [attributes, says] :
         {std::pair{"attributes { stereo_mode SIDE_BY_SIDE }", "expected AUTO, PASSIVE"},
          std::pair{"attributes { stereo_anaglyph_left_mask [ PURPLE ] }",
                    "expected a list of RED, GREEN and BLUE"},
          std::pair{"attributes { stereo_anaglyph_right_mask RED }", "in brackets"}}) {
        SCOPED_TRACE(attributes);
        try {
            plan(config(attributes));
            FAIL() << "planned";
        } catch (const UnsupportedError& e) {
            FAIL() << "refused as unsupported: " << e.what();
        } catch (const ConfigError& e) {
            EXPECT_THAT(e.what(), HasSubstr(says));
        }
    }
}

// One image or two is the destination's to say.
TEST(StereoMode, AStereoAttributeBelowTheDestinationIsRefused) {
    try {
        plan(config("", "STEREO", "attributes { stereo_mode ANAGLYPH }"));
        FAIL() << "planned";
    } catch (const UnsupportedError& e) {
        EXPECT_THAT(e.what(), HasSubstr("stereo attribute below the destination compound"));
    }
}

// The render client gets the masks in the plan message, and `tessera plan`
// shows them.
TEST(StereoMode, TheAnaglyphTravelsInThePlanMessageAndIsPrinted) {
    const FramePlan p =
        plan(config("attributes { stereo_mode ANAGLYPH stereo_anaglyph_right_mask [ GREEN ] }"));
    const FramePlan back = from_proto(to_proto(p, frame_consumers(p)));
    ASSERT_TRUE(back.destinations[0].anaglyph);
    EXPECT_EQ(*back.destinations[0].anaglyph, *p.destinations[0].anaglyph);
    EXPECT_THAT(frame_plan_json(p, -1),
                HasSubstr(R"("anaglyph":{"left_mask":["red"],"right_mask":["green"]})"));
    EXPECT_THAT(frame_plan_text(p), HasSubstr("anaglyph left [ red ] right [ green ]"));
}

TEST(StereoMode, InheritedAttributesAreOverriddenByTheCompoundsOwn) {
    const StereoAttributes parent{StereoMode::anaglyph, ColorMask{true, false, false},
                                  std::nullopt};
    const StereoAttributes own{StereoMode::passive, std::nullopt, ColorMask{false, false, true}};
    const StereoAttributes both = inherit(parent, own);
    EXPECT_EQ(both.mode, StereoMode::passive);
    EXPECT_EQ(both.left, parent.left);
    EXPECT_EQ(both.right, own.right);
}

}  // namespace
}  // namespace tessera::core
