#include <gtest/gtest.h>

#include "tessera/core/parse.hpp"
#include "tessera/core/print.hpp"

namespace tessera::core {
namespace {

ConfigFile round_trip(const ConfigFile& file) {
    return parse_config(print_config(file), "printed");
}

TEST(Printer, WritesCanonicalEqualizer1xText) {
    const ConfigFile file = parse_config(R"(#Equalizer 1.1 ascii
server { config { latency 2 appNode { pipe { window { viewport [ 0 0 640 480 ]
  channel { name "c1" } } } }
  compound { channel "c1" buffer [ COLOR DEPTH ] compound { range [ 0 .5 ] outputframe { name "f" } }
             inputframe { name "f" } } } })",
                                         "t.eqc");
    EXPECT_EQ(print_config(file), R"(#Equalizer 1.1 ascii

server
{
    config
    {
        latency 2
        appNode
        {
            pipe
            {
                window
                {
                    viewport [ 0 0 640 480 ]
                    channel
                    {
                        name "c1"
                    }
                }
            }
        }
        compound
        {
            channel "c1"
            buffer [ COLOR DEPTH ]
            compound
            {
                range [ 0 0.5 ]
                outputframe { name "f" }
            }
            inputframe { name "f" }
        }
    }
}
)");
}

TEST(Printer, PapersFormHasNoHeader) {
    const ConfigFile file = parse_config("server { config { } }", "t.eqc");
    EXPECT_EQ(print_config(file), "server\n{\n    config\n    {\n    }\n}\n");
}

TEST(Printer, DoublesRoundTripExactly) {
    ConfigFile file = parse_config("server { config { compound { } } }", "t.eqc");
    Compound& compound = file.configs[0].compounds[0];
    compound.range = Range{0.1 + 0.2, 1.0 / 3.0};
    compound.viewport = Viewport{1e-300, 5e-324, 0.7, 1 - 1e-16};
    const ConfigFile back = round_trip(file);
    EXPECT_EQ(back.configs[0].compounds[0].range, compound.range);
    EXPECT_EQ(back.configs[0].compounds[0].viewport, compound.viewport);
}

TEST(Printer, QuotesAndBackslashesInNamesAreEscaped) {
    ConfigFile file = parse_config("server { config { } }", "t.eqc");
    file.configs[0].name = "a \"quoted\" \\ name";
    EXPECT_EQ(round_trip(file), file);
}

TEST(Printer, NullLayoutIsWrittenOff) {
    const ConfigFile file =
        parse_config("server { config { canvas { layout OFF layout \"x\" layout 1 } } }", "t.eqc");
    const std::string text = print_config(file);
    EXPECT_NE(text.find("layout OFF\n"), std::string::npos) << text;
    EXPECT_EQ(round_trip(file), file);
}

TEST(Printer, EveryCompoundAttributeRoundTrips) {
    const ConfigFile file = parse_config(R"(server { config {
  layout { view { mode MONO observer 0 wall { bottom_left [ -1 -1 -1 ] bottom_right [ 1 -1 -1 ]
                                              top_left [ -1 1 -1 ] type HMD } } }
  canvas { layout 0 projection { origin [ 0 1 0 ] distance 2 fov [ 30 20 ] hpr [ 1 2 3 ] }
           segment { channel "c" eye [ RIGHT ] swapbarrier { NV_group 2 } } }
  compound { name "root" channel ( canvas 0 segment 0 layout 0 view 0 ) task [ ] eye [ LEFT RIGHT ]
    viewport [ 0 0 .5 1 ] period 2 phase 1 pixel [ 0 0 2 1 ] subpixel [ 1 2 ] zoom [ 2 2 ]
    swapbarrier { name "b" NV_barrier 3 } compositing radix_k 4
    attributes { stereo_mode PASSIVE }
    load_equalizer { mode VERTICAL damping 0.25 } DFR_equalizer { framerate 15 }
    tile_equalizer { name "t" size [ 8 8 ] }
    compound { channel "c" inputframe { name "i" } outputframe { type memory viewport [ 0 0 1 1 ] } }
  } } })",
                                         "t.eqc");
    EXPECT_EQ(round_trip(file), file);
    EXPECT_EQ(print_config(round_trip(file)), print_config(file));
}

TEST(Printer, EqualityIgnoresWhereAnElementWasRead) {
    const ConfigFile a = parse_config("server { config { compound { } } }", "a.eqc");
    const ConfigFile b = parse_config("server {\n\n config {\n compound { } } }", "b.eqc");
    EXPECT_NE(a.configs[0].compounds[0].where.line, b.configs[0].compounds[0].where.line);
    EXPECT_EQ(a, b);
}

TEST(Printer, EqualityNoticesADifferentValue) {
    const ConfigFile a = parse_config("server { config { compound { range [ 0 .5 ] } } }", "t.eqc");
    const ConfigFile b = parse_config("server { config { compound { range [ 0 .6 ] } } }", "t.eqc");
    EXPECT_NE(a, b);
}

}  // namespace
}  // namespace tessera::core
