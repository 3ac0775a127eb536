#include <gtest/gtest.h>

#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"

namespace tessera::core {
namespace {

// A config with the given body and one channel "c1" on one window.
std::string with_resources(const std::string& body) {
    return "server { config { appNode { pipe { window { channel { name \"c1\" } } } }\n" + body +
           "\n} }";
}

Compound only_compound(const std::string& compound_text) {
    const ConfigFile file = parse_config(with_resources(compound_text), "t.eqc");
    return file.configs.at(0).compounds.at(0);
}

std::string error_of(const std::string& text) {
    try {
        parse_config(text, "t.eqc");
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "no error";
}

TEST(Parser, ReadsThePapersForm) {
    const ConfigFile file = parse_config(R"(
server {
  config {
    latency 2
    node {
      pipe {
        window {
          attributes { hint_fullscreen ON }
          viewport [ 0 0 1280 1024 ]
          channel { name "dest" viewport [ 0 0 .5 1 ] }
        }
      }
    }
    compound {
      channel "dest"
      task [ CLEAR DRAW ASSEMBLE READBACK ]
      buffer [ COLOR DEPTH ]
      eye [ CYCLOP ]
      wall { bottom_left [ -1 -1 -2 ] bottom_right [ 1 -1 -2 ] top_left [ -1 1 -2 ] }
      compound { range [ 0 .5 ] outputframe { name "f1" buffer [ COLOR DEPTH ] } }
      inputframe { name "f1" }
    }
  }
})",
                                         "paper.eqc");
    EXPECT_TRUE(file.version.empty());
    ASSERT_EQ(file.configs.size(), 1u);
    const Config& config = file.configs[0];
    EXPECT_EQ(config.latency, 2);
    const Window& window = config.nodes.at(0).pipes.at(0).windows.at(0);
    EXPECT_EQ(window.viewport, WindowViewport(PixelViewport{0, 0, 1280, 1024}));
    EXPECT_EQ(window.attributes, (std::vector<Attribute>{{"hint_fullscreen", "ON", {}}}));
    EXPECT_EQ(window.channels.at(0).viewport, (Viewport{0, 0, .5, 1}));
    const Compound& root = config.compounds.at(0);
    EXPECT_EQ(root.channel, ChannelRef(std::string("dest")));
    EXPECT_EQ(root.tasks, all_tasks());
    EXPECT_EQ(root.buffers, BufferMask(Buffer::color) | Buffer::depth);
    EXPECT_EQ(root.eyes, EyeMask(Eye::cyclop));
    EXPECT_EQ(root.frustum, Frustum(Wall{{-1, -1, -2}, {1, -1, -2}, {-1, 1, -2}}));
    EXPECT_EQ(root.children.at(0).range, (Range{0, .5}));
    EXPECT_EQ(root.children.at(0).output_frames.at(0).name, "f1");
    EXPECT_EQ(root.input_frames.at(0).name, "f1");
    EXPECT_EQ(root.where.line, 14);
    EXPECT_EQ(root.where.file, "paper.eqc");
}

TEST(Parser, ReadsTheEqualizer1xHeaderGlobalAndConnections) {
    const ConfigFile file = parse_config(R"(#Equalizer 1.1 ascii
global { EQ_WINDOW_IATTR_HINT_FULLSCREEN ON EQ_NODE_CATTR_LAUNCH_COMMAND_QUOTE '"'
         EQ_COMPOUND_IATTR_STEREO_ANAGLYPH_LEFT_MASK [ RED ] EQ_NODE_SATTR_LAUNCH_COMMAND "ssh %h" }
server {
  connection { hostname "127.0.0.1" type RSP port 4242 }
  config {
    appNode { connection { hostname "a" } pipe { device 1 port 0 window { channel { name "c" } } } }
    node { name "render" host "b" attributes { thread_model DRAW_SYNC } }
  }
})",
                                         "t.eqc");
    EXPECT_EQ(file.version, "1.1");
    ASSERT_EQ(file.global.size(), 4u);
    EXPECT_EQ(file.global[1].value, "'\"'");
    EXPECT_EQ(file.global[2].value, "[ RED ]");
    EXPECT_EQ(file.global[3].value, "\"ssh %h\"");
    ASSERT_EQ(file.server_connections.size(), 1u);
    EXPECT_EQ(file.server_connections[0].attributes,
              (std::vector<Attribute>{
                  {"hostname", "\"127.0.0.1\"", {}}, {"type", "RSP", {}}, {"port", "4242", {}}}));
    const Config& config = file.configs.at(0);
    EXPECT_TRUE(config.nodes.at(0).app_node);
    EXPECT_EQ(config.nodes[0].pipes.at(0).device, 1);
    EXPECT_EQ(config.nodes[0].pipes[0].port, 0);
    EXPECT_FALSE(config.nodes.at(1).app_node);
    EXPECT_EQ(config.nodes[1].host, "b");
    EXPECT_EQ(config.nodes[1].attributes.at(0).value, "DRAW_SYNC");
}

TEST(Parser, WindowViewportAboveOneIsInPixels) {
    const ConfigFile fractions = parse_config(
        "server { config { node { pipe { window { viewport [ .25 .25 .5 .5 ] } } } } }", "t.eqc");
    EXPECT_EQ(fractions.configs[0].nodes[0].pipes[0].windows[0].viewport,
              WindowViewport(Viewport{.25, .25, .5, .5}));
    const ConfigFile pixels = parse_config(
        "server { config { node { pipe { window { viewport [ 0 0 1 2 ] } } } } }", "t.eqc");
    EXPECT_EQ(pixels.configs[0].nodes[0].pipes[0].windows[0].viewport,
              WindowViewport(PixelViewport{0, 0, 1, 2}));
}

TEST(Parser, PixelWindowViewportNeedsIntegers) {
    EXPECT_EQ(
        error_of("server { config { node { pipe { window { viewport [ 0 0 10.5 2 ] } } } } }"),
        "t.eqc:1:42: window viewport in pixels needs integers, got 10.5");
}

TEST(Parser, ReadsObserverLayoutViewCanvasSegment) {
    const ConfigFile file = parse_config(with_resources(R"(
observer { name "head" eye_base 0.05 focus_distance 1. focus_mode relative_to_observer }
layout { name "L" view { name "V" mode STEREO observer "head" viewport [ 0 0 .5 1 ]
                         projection { origin [ 0 0 1 ] distance 3 fov [ 54 40 ] hpr [ 50 0 0 ] }
                         attributes { deflect_host "localhost" } } }
canvas { name "C" layout "L" layout 0 layout OFF
         wall { bottom_left [ -1 -1 -1 ] bottom_right [ 1 -1 -1 ] top_left [ -1 1 -1 ] type HMD }
         swapbarrier { name "sb" }
         segment { name "S" channel "c1" viewport [ 0 0 1 1 ] eye [ LEFT CYCLOP ]
                   swapbarrier { NV_group 1 NV_barrier 0 } } })"),
                                         "t.eqc");
    const Config& config = file.configs.at(0);
    const Observer& observer = config.observers.at(0);
    EXPECT_EQ(observer.name, "head");
    EXPECT_EQ(observer.attributes,
              (std::vector<Attribute>{{"eye_base", "0.05", {}},
                                      {"focus_distance", "1.", {}},
                                      {"focus_mode", "relative_to_observer", {}}}));
    const View& view = config.layouts.at(0).views.at(0);
    EXPECT_EQ(view.mode, View::Mode::stereo);
    EXPECT_EQ(view.observer, Ref(std::string("head")));
    EXPECT_EQ(view.frustum, Frustum(Projection{{0, 0, 1}, 3, {54, 40}, {50, 0, 0}}));
    EXPECT_EQ(view.attributes.at(0).name, "deflect_host");
    const Canvas& canvas = config.canvases.at(0);
    EXPECT_EQ(canvas.layouts, (std::vector<Ref>{std::string("L"), 0, layout_off}));
    EXPECT_EQ(std::get<Wall>(*canvas.frustum).type, Wall::Type::hmd);
    EXPECT_EQ(canvas.swap_barrier->name, "sb");
    const Segment& segment = canvas.segments.at(0);
    EXPECT_EQ(segment.channel, Ref(std::string("c1")));
    EXPECT_EQ(segment.eyes, EyeMask(Eye::left) | Eye::cyclop);
    EXPECT_TRUE(segment.swap_barrier->nv_group);
    EXPECT_EQ(segment.swap_barrier->nv_group_id, 1);
    EXPECT_TRUE(segment.swap_barrier->nv_barrier);
    EXPECT_EQ(segment.swap_barrier->nv_barrier_id, 0);
}

TEST(Parser, DestinationChannelPartsComeInAnyOrder) {
    const Compound compound =
        only_compound("compound { channel ( view 1 segment 0 layout \"Wall\" canvas 0 ) }");
    EXPECT_EQ(compound.channel, ChannelRef(ViewSegmentRef{0, 0, std::string("Wall"), 1}));
    EXPECT_EQ(compound.channel_where.column, 20);
}

TEST(Parser, DestinationChannelPartsMayBeLeftOut) {
    const Compound compound = only_compound("compound { channel ( layout \"Wall\" ) }");
    EXPECT_EQ(compound.channel, ChannelRef(ViewSegmentRef{{}, {}, std::string("Wall"), {}}));
}

TEST(Parser, ReadsFramesWithTheirAttributes) {
    const Compound compound = only_compound(
        "compound { outputframe { name \"f\" buffer [ COLOR ] viewport [ 0 0 1 .5 ] type texture }"
        " outputframe {} inputframe { name \"f\" zoom [ 2 2 ] } }");
    ASSERT_EQ(compound.output_frames.size(), 2u);
    const Frame& out = compound.output_frames[0];
    EXPECT_EQ(out.name, "f");
    EXPECT_EQ(out.buffers, BufferMask(Buffer::color));
    EXPECT_EQ(out.viewport, (Viewport{0, 0, 1, .5}));
    EXPECT_EQ(out.type, Frame::Type::texture);
    EXPECT_TRUE(compound.output_frames[1].name.empty());
    EXPECT_EQ(compound.input_frames.at(0).zoom, (std::array<double, 2>{2, 2}));
}

TEST(Parser, ReadsEveryEqualizer) {
    const Compound compound = only_compound(R"(compound {
        load_equalizer { mode 2D damping .5 } tree_equalizer { mode DB boundary [ 2 2 ] }
        view_equalizer {} framerate_equalizer {} DFR_equalizer { framerate 15 damping 0.5 }
        monitor_equalizer {} tile_equalizer { name "t" size [ 64 32 ] } tile_equalizer { size 0.01 } })");
    ASSERT_EQ(compound.equalizers.size(), 8u);
    EXPECT_EQ(compound.equalizers[0].kind, Equalizer::Kind::load);
    EXPECT_EQ(compound.equalizers[0].mode, Equalizer::Mode::two_d);
    EXPECT_EQ(compound.equalizers[0].damping, .5);
    EXPECT_EQ(compound.equalizers[1].kind, Equalizer::Kind::tree);
    EXPECT_EQ(compound.equalizers[1].attributes.at(0).value, "[ 2 2 ]");
    EXPECT_EQ(compound.equalizers[2].kind, Equalizer::Kind::view);
    EXPECT_EQ(compound.equalizers[3].kind, Equalizer::Kind::framerate);
    EXPECT_EQ(compound.equalizers[4].framerate, 15);
    EXPECT_EQ(compound.equalizers[5].kind, Equalizer::Kind::monitor);
    EXPECT_EQ(compound.equalizers[6].tile_size, (std::array<int, 2>{64, 32}));
    EXPECT_EQ(compound.equalizers[7].attributes.at(0).value, "0.01");
}

TEST(Parser, ReadsDecompositionsThePlannerRefuses) {
    const Compound compound = only_compound(
        "compound { period 3 phase 1 pixel [ 1 0 2 1 ] subpixel [ 0 2 ] zoom [ .5 .5 ] }");
    EXPECT_EQ(compound.period, 3);
    EXPECT_EQ(compound.phase, 1);
    EXPECT_EQ(compound.pixel->values, (std::array<int, 4>{1, 0, 2, 1}));
    EXPECT_EQ(compound.subpixel->values, (std::array<int, 4>{0, 2, 0, 0}));
    EXPECT_EQ(compound.zoom, (std::array<double, 2>{.5, .5}));
}

TEST(Parser, BuffersIsASynonymOfBuffer) {
    EXPECT_EQ(only_compound("compound { buffers [ DEPTH ] }").buffers, BufferMask(Buffer::depth));
}

TEST(Parser, EmptyTaskListIsKeptAsNoTasks) {
    const Compound compound = only_compound("compound { task [ ] }");
    ASSERT_TRUE(compound.tasks.has_value());
    EXPECT_TRUE(compound.tasks->empty());
}

TEST(Parser, ReadsTheCompositingShorthand) {
    EXPECT_EQ(only_compound("compound { compositing direct_send }").compositing,
              Compositing::direct_send);
    EXPECT_EQ(only_compound("compound { compositing binary_swap }").compositing,
              Compositing::binary_swap);
    const Compound radix = only_compound("compound { compositing radix_k }");
    EXPECT_EQ(radix.compositing, Compositing::radix_k);
    EXPECT_EQ(radix.radix, std::nullopt);
    EXPECT_EQ(only_compound("compound { compositing radix_k 4 }").radix, 4);
}

TEST(Parser, UnknownCompositingNamesEverySchedule) {
    EXPECT_EQ(error_of("server { config { compound { compositing radix } } }"),
              "t.eqc:1:42: unexpected \"radix\" in compound compositing; expected one of: "
              "direct_send, binary_swap, radix_k");
}

TEST(Parser, RefusesARadixBelowTwo) {
    EXPECT_EQ(error_of("server { config { compound { compositing radix_k 1 } } }"),
              "t.eqc:1:50: unexpected number 1 in compositing radix_k; expected a group size "
              "of 2 or more");
}

TEST(Parser, ReadsCompoundAttributes) {
    const Compound compound = only_compound(
        "compound { attributes { stereo_mode ANAGLYPH stereo_anaglyph_left_mask [ RED ] } }");
    EXPECT_EQ(compound.attributes,
              (std::vector<Attribute>{{"stereo_mode", "ANAGLYPH", {}},
                                      {"stereo_anaglyph_left_mask", "[ RED ]", {}}}));
}

TEST(Parser, UnknownCompoundKeywordListsWhatIsExpected) {
    EXPECT_EQ(
        error_of("server { config { compound { chanel \"c1\" } } }"),
        "t.eqc:1:30: unexpected \"chanel\" in compound; expected one of: name, channel, task, "
        "buffer, buffers, viewport, range, eye, wall, projection, swapbarrier, inputframe, "
        "outputframe, load_equalizer, tree_equalizer, view_equalizer, framerate_equalizer, "
        "DFR_equalizer, monitor_equalizer, tile_equalizer, attributes, period, phase, pixel, "
        "subpixel, zoom, compositing, compound, }");
}

TEST(Parser, UnknownTaskNamesTheChoices) {
    EXPECT_EQ(error_of("server { config { compound { task [ CLEAR PAINT ] } } }"),
              "t.eqc:1:43: unexpected \"PAINT\" in compound task; expected one of: CLEAR, DRAW, "
              "ASSEMBLE, READBACK, ]");
}

TEST(Parser, ShortViewportSaysHowManyNumbers) {
    EXPECT_EQ(error_of("server { config { compound { viewport [ 0 0 1 ] } } }"),
              "t.eqc:1:47: unexpected \"]\" in compound viewport; expected a number");
}

TEST(Parser, UnknownWindowAttribute) {
    EXPECT_EQ(
        error_of(
            "server { config { node { pipe { window { attributes { hint_colour ON } } } } } }"),
        "t.eqc:1:55: unexpected \"hint_colour\" in window attributes; expected one of: "
        "hint_stereo, hint_doublebuffer, hint_fullscreen, hint_decoration, hint_swapsync, "
        "hint_drawable, hint_statistics, hint_screensaver, hint_grab_pointer, hint_core_profile, "
        "hint_opengl_major, hint_opengl_minor, planes_color, planes_alpha, planes_depth, "
        "planes_stencil, planes_accum, planes_accum_alpha, planes_samples, }");
}

TEST(Parser, UnknownEqualizerModeNamesTheChoices) {
    EXPECT_EQ(error_of("server { config { compound { load_equalizer { mode 3D } } } }"),
              "t.eqc:1:52: unexpected \"3D\" in load_equalizer mode; expected one of: 2D, DB, "
              "HORIZONTAL, VERTICAL");
}

TEST(Parser, LatencyMustBeAnInteger) {
    EXPECT_EQ(error_of("server { config { latency 1.5 } }"),
              "t.eqc:1:27: unexpected number 1.5 in config latency; expected an integer");
}

TEST(Parser, MissingCloseBraceReportsEndOfFile) {
    EXPECT_EQ(error_of("server { config {\n"),
              "t.eqc:2:1: unexpected end of file in config; expected one of: name, latency, "
              "attributes, appNode, node, observer, layout, canvas, compound, }");
}

TEST(Parser, TextAfterServerIsAnError) {
    EXPECT_EQ(
        error_of("server { } server { }"),
        "t.eqc:1:12: unexpected \"server\" in the file; expected end of file after server { }");
}

TEST(Parser, FileMustStartWithServer) {
    EXPECT_EQ(error_of("config { }"),
              "t.eqc:1:1: unexpected \"config\" in the file; expected global, server");
}

TEST(Parser, ChannelPartNamedTwiceIsAnError) {
    EXPECT_EQ(error_of("server { config { compound { channel ( view 0 view 1 ) } } }"),
              "t.eqc:1:47: channel ( ) names view twice");
}

std::string nested_compounds(int depth) {
    std::string text = "server { config { ";
    for (int i = 0; i < depth; ++i) text += "compound { ";
    for (int i = 0; i < depth; ++i) text += "} ";
    return text + "} }";
}

TEST(Parser, CompoundsNestSixtyFourDeep) {
    EXPECT_NO_THROW(parse_config(nested_compounds(64), "t.eqc"));
}

TEST(Parser, DeeperNestingIsRefusedBeforeItExhaustsTheStack) {
    EXPECT_EQ(error_of(nested_compounds(65)), "t.eqc:1:723: compounds nested deeper than 64");
    EXPECT_EQ(error_of(nested_compounds(100000)), "t.eqc:1:723: compounds nested deeper than 64");
}

}  // namespace
}  // namespace tessera::core
