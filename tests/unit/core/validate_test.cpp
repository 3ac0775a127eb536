#include "tessera/core/validate.hpp"

#include <gtest/gtest.h>

#include "tessera/core/parse.hpp"

namespace tessera::core {
namespace {

// Two channels on one window, so compounds below have something to name.
const char* const resources = R"(#Equalizer 1.1 ascii
server { config {
  appNode { pipe { window {
    channel { name "channel1" }
    channel { name "channel2" } } } }
)";

std::vector<std::string> faults(const std::string& body, const std::string& file = "t.eqc") {
    std::vector<std::string> out;
    for (const ConfigError& e : validation_errors(parse_config(resources + body + "\n} }", file)))
        out.push_back(e.what());
    return out;
}

using Faults = std::vector<std::string>;

TEST(Validate, ValidConfigHasNoFaults) {
    EXPECT_EQ(faults(R"(compound { channel "channel1" buffer [ COLOR DEPTH ]
  compound { range [ 0 .5 ] }
  compound { channel "channel2" range [ .5 1 ] outputframe { } }
  inputframe { name "frame.channel2" } })"),
              Faults{});
}

TEST(Validate, UnknownCompoundChannelListsTheKnownOnes) {
    EXPECT_EQ(faults("compound {\n  channel \"chanel2\" }", "2D.eqc"),
              Faults{"2D.eqc:7:11: unknown channel \"chanel2\" (known: channel1, channel2)"});
}

TEST(Validate, UnknownSegmentChannel) {
    EXPECT_EQ(faults("layout { view { } } canvas { layout 0 segment { channel \"nope\" } }"),
              Faults{"t.eqc:6:57: unknown channel \"nope\" (known: channel1, channel2)"});
}

TEST(Validate, SegmentIndexOutOfRange) {
    EXPECT_EQ(faults("layout { view { } } canvas { layout 0 segment { channel \"channel1\" } }\n"
                     "compound { channel ( segment 1 view 0 ) }"),
              Faults{"t.eqc:7:20: unknown segment index 1 of canvas 0 (1 segment)"});
}

TEST(Validate, ViewIndexOutOfRange) {
    EXPECT_EQ(
        faults(
            "layout { name \"L\" view { } } canvas { layout 0 segment { channel \"channel1\" } }\n"
            "compound { channel ( segment 0 view 2 ) }"),
        Faults{"t.eqc:7:20: unknown view index 2 of layout \"L\" (1 view)"});
}

TEST(Validate, LayoutNotOnTheCanvas) {
    EXPECT_EQ(faults("layout { name \"A\" view { } } layout { name \"B\" view { } }\n"
                     "canvas { layout \"A\" segment { channel \"channel1\" } }\n"
                     "compound { channel ( layout \"B\" segment 0 view 0 ) }"),
              Faults{"t.eqc:8:20: layout \"B\" is not on canvas 0"});
}

TEST(Validate, UnknownCanvasLayout) {
    EXPECT_EQ(faults("layout { name \"A\" view { } } canvas { layout \"Z\" }"),
              Faults{"t.eqc:6:30: unknown layout \"Z\" (1 layout: A)"});
}

TEST(Validate, UnknownViewObserver) {
    EXPECT_EQ(faults("observer { name \"head\" } layout { view { observer 1 } }"),
              Faults{"t.eqc:6:35: unknown observer index 1 (1 observer: head)"});
}

TEST(Validate, InputFrameWithoutOutputFrame) {
    EXPECT_EQ(faults("compound { channel \"channel1\"\n"
                     "  compound { channel \"channel2\" outputframe { name \"f1\" } }\n"
                     "  inputframe { name \"f2\" } }"),
              Faults{"t.eqc:8:3: input frame \"f2\" has no matching output frame (output frames of "
                     "this compound tree: f1)"});
}

TEST(Validate, DefaultOutputFrameIsNamedAfterTheChannel) {
    EXPECT_EQ(faults("compound { channel \"channel1\"\n"
                     "  compound { channel \"channel2\" outputframe { } }\n"
                     "  inputframe { name \"frame.channel1\" } }"),
              Faults{"t.eqc:8:3: input frame \"frame.channel1\" has no matching output frame "
                     "(output frames of this compound tree: frame.channel2)"});
}

TEST(Validate, DestinationChannelIsNamedAfterTheSegmentChannel) {
    // Equalizer copies the segment's channel, name included, for the
    // generated destination channel; its default frame name follows.
    EXPECT_EQ(faults("layout { view { } } canvas { layout 0 segment { channel \"channel2\" } }\n"
                     "compound { channel \"channel1\"\n"
                     "  compound { channel ( segment 0 view 0 ) outputframe { } }\n"
                     "  inputframe { name \"frame.channel2\" } }"),
              Faults{});
}

TEST(Validate, OutputFramesOfOtherCompoundTreesDoNotMatch) {
    EXPECT_EQ(faults("compound { channel \"channel2\" outputframe { name \"f\" } }\n"
                     "compound { channel \"channel1\" inputframe { name \"f\" } }"),
              Faults{"t.eqc:7:31: input frame \"f\" has no matching output frame (output frames of "
                     "this compound tree: none)"});
}

TEST(Validate, FrameRoutingCycle) {
    EXPECT_EQ(
        faults("compound { channel \"channel1\"\n"
               "  compound { name \"A\" outputframe { name \"a\" } inputframe { name \"b\" } }\n"
               "  compound { name \"B\" outputframe { name \"b\" } inputframe { name \"a\" } } }"),
        Faults{"t.eqc:7:3: frame routing cycle: compound \"A\" waits for frame \"b\" from "
               "compound \"B\" waits for frame \"a\" from compound \"A\""});
}

TEST(Validate, CompoundWaitingOnItsOwnFrameIsACycle) {
    EXPECT_EQ(faults("compound { channel \"channel1\" outputframe { name \"a\" } inputframe { name "
                     "\"a\" } }"),
              Faults{"t.eqc:6:1: frame routing cycle: compound at 6:1 waits for frame \"a\" from "
                     "compound at 6:1"});
}

TEST(Validate, DuplicateOutputFrameName) {
    EXPECT_EQ(faults("compound { channel \"channel1\"\n"
                     "  compound { outputframe { name \"f\" } }\n"
                     "  compound { outputframe { name \"f\" } } inputframe { name \"f\" } }"),
              Faults{"t.eqc:8:14: duplicate output frame name \"f\" (first at t.eqc:7:14)"});
}

TEST(Validate, DPlexPhasesMayShareAnOutputFrame) {
    EXPECT_EQ(
        faults("compound { channel \"channel1\"\n"
               "  compound { channel \"channel2\" period 2 phase 0 outputframe { name \"d\" } }\n"
               "  compound { period 2 phase 1 outputframe { name \"d\" } }\n"
               "  inputframe { name \"d\" } }"),
        Faults{});
}

TEST(Validate, DPlexPhaseWithinThePeriod) {
    EXPECT_EQ(faults("compound { channel \"channel1\"\n"
                     "  compound { period 2 phase 2 }\n"
                     "  compound { period 0 } }"),
              (Faults{"t.eqc:7:3: phase 2: expected 0 to period - 1 (period 2)",
                      "t.eqc:8:3: period 0: expected 1 or more"}));
}

TEST(Validate, CompoundViewportOutsideTheUnitSquare) {
    EXPECT_EQ(faults("compound { channel \"channel1\" viewport [ .5 0 .6 1 ] }"),
              Faults{"t.eqc:6:1: compound viewport [ 0.5 0 0.6 1 ] is outside [0,1]"});
}

TEST(Validate, EmptyViewport) {
    EXPECT_EQ(faults("compound { channel \"channel1\" viewport [ 0 0 0 1 ] }"),
              Faults{"t.eqc:6:1: compound viewport [ 0 0 0 1 ] is empty"});
}

TEST(Validate, FourDecimalThirdsAreInside) {
    EXPECT_EQ(faults("compound { channel \"channel1\" viewport [ .6667 0 .3334 1 ] }"), Faults{});
}

TEST(Validate, OutputFrameViewportIsChecked) {
    EXPECT_EQ(faults("compound { channel \"channel1\" outputframe { viewport [ 0 -.5 1 .5 ] } }"),
              Faults{"t.eqc:6:31: output frame viewport [ 0 -0.5 1 0.5 ] is outside [0,1]"});
}

TEST(Validate, RangeOutsideTheUnitInterval) {
    EXPECT_EQ(faults("compound { channel \"channel1\" range [ .5 1.5 ] }"),
              Faults{"t.eqc:6:1: range [ 0.5 1.5 ] is outside [0,1]"});
}

TEST(Validate, EmptyRange) {
    EXPECT_EQ(faults("compound { channel \"channel1\" range [ .5 .5 ] }"),
              Faults{"t.eqc:6:1: range [ 0.5 0.5 ] is empty"});
}

TEST(Validate, DuplicateChannelName) {
    const std::string text = R"(server { config { node { pipe {
  window { channel { name "c" } }
  window { channel { name "c" } } } } } })";
    const std::vector<ConfigError> errors = validation_errors(parse_config(text, "t.eqc"));
    ASSERT_EQ(errors.size(), 1u);
    EXPECT_STREQ(errors[0].what(),
                 "t.eqc:3:12: duplicate channel name \"c\" (first at t.eqc:2:12)");
}

TEST(Validate, DuplicateLayoutName) {
    EXPECT_EQ(faults("layout { name \"L\" }\nlayout { name \"L\" }"),
              Faults{"t.eqc:7:1: duplicate layout name \"L\" (first at t.eqc:6:1)"});
}

TEST(Validate, DuplicateSegmentNameWithinACanvas) {
    EXPECT_EQ(faults("layout { view { } }\n"
                     "canvas { layout 0 segment { name \"s\" channel \"channel1\" }\n"
                     "  segment { name \"s\" channel \"channel2\" } }"),
              Faults{"t.eqc:8:3: duplicate segment name \"s\" (first at t.eqc:7:19)"});
}

TEST(Validate, DuplicateObserverName) {
    EXPECT_EQ(faults("observer { name \"head\" } observer { name \"head\" }"),
              Faults{"t.eqc:6:26: duplicate observer name \"head\" (first at t.eqc:6:1)"});
}

TEST(Validate, SegmentChannelIndexOutOfRange) {
    EXPECT_EQ(faults("layout { view { } } canvas { layout 0 segment { channel 2 } }"),
              Faults{"t.eqc:6:57: channel index 2 out of range (2 channels)"});
}

TEST(Validate, UnknownCanvasInADestinationChannel) {
    EXPECT_EQ(faults("compound { channel ( canvas \"Wall\" segment 0 view 0 ) }"),
              Faults{"t.eqc:6:20: unknown canvas \"Wall\" (0 canvases: none named)"});
}

TEST(Validate, LeftEyeAloneInAMonoViewRendersNothing) {
    EXPECT_EQ(
        faults(
            "layout { name \"L\" view { } } canvas { layout 0 segment { channel \"channel1\" } }\n"
            "compound { channel ( segment 0 view 0 )\n"
            "  compound { eye [ LEFT ] } }"),
        Faults{"t.eqc:8:3: eye pass [ LEFT ] renders nothing: view 0 of layout \"L\" is MONO "
               "(set its mode STEREO or add CYCLOP)"});
}

TEST(Validate, EyePassWithCyclopWorksInAMonoView) {
    EXPECT_EQ(faults("layout { view { } } canvas { layout 0 segment { channel \"channel1\" } }\n"
                     "compound { channel ( segment 0 view 0 ) compound { eye [ LEFT CYCLOP ] } }"),
              Faults{});
}

TEST(Validate, EyePassInAStereoView) {
    EXPECT_EQ(
        faults(
            "layout { view { mode STEREO } } canvas { layout 0 segment { channel \"channel1\" } }\n"
            "compound { channel ( segment 0 view 0 ) compound { eye [ RIGHT ] } }"),
        Faults{});
}

TEST(Validate, EyePassOnAPassiveStereoSegment) {
    EXPECT_EQ(faults("layout { view { } }\n"
                     "canvas { layout 0 segment { channel \"channel1\" eye [ LEFT ] } }\n"
                     "compound { channel ( segment 0 view 0 ) eye [ LEFT ] }"),
              Faults{});
}

TEST(Validate, EyePassWithAStereoModeAttribute) {
    EXPECT_EQ(faults("layout { view { } } canvas { layout 0 segment { channel \"channel1\" } }\n"
                     "compound { channel ( segment 0 view 0 ) attributes { stereo_mode ANAGLYPH }\n"
                     "  compound { eye [ LEFT ] } compound { eye [ RIGHT ] } }"),
              Faults{});
}

TEST(Validate, NegativeLatency) {
    EXPECT_EQ(
        validation_errors(parse_config("server { config { latency -1 } }", "t.eqc")).at(0).what(),
        std::string("t.eqc:1:10: latency must be >= 0, got -1"));
}

TEST(Validate, ReportsEveryFaultInDocumentOrder) {
    EXPECT_EQ(faults("compound { channel \"x\" }\ncompound { channel \"y\" range [ 1 0 ] }"),
              (Faults{"t.eqc:6:20: unknown channel \"x\" (known: channel1, channel2)",
                      "t.eqc:7:20: unknown channel \"y\" (known: channel1, channel2)",
                      "t.eqc:7:1: range [ 1 0 ] is empty"}));
}

TEST(Validate, ThrowingFormRaisesTheFirstFault) {
    const ConfigFile file = parse_config(
        std::string(resources) + "compound { channel \"x\" }\ncompound { channel \"y\" } } }",
        "t.eqc");
    try {
        validate(file);
        FAIL() << "validate accepted an unknown channel";
    } catch (const ConfigError& e) {
        EXPECT_STREQ(e.what(), "t.eqc:6:20: unknown channel \"x\" (known: channel1, channel2)");
        EXPECT_EQ(e.where().line, 6);
    }
}

TEST(Validate, ThrowingFormAcceptsAValidConfig) {
    EXPECT_NO_THROW(validate(
        parse_config(std::string(resources) + "compound { channel \"channel1\" } } }", "t.eqc")));
}

}  // namespace
}  // namespace tessera::core
