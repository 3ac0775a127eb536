#include "tessera/core/config_json.hpp"

#include <gtest/gtest.h>

#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"

namespace tessera::core {
namespace {

std::string error_of(std::string_view json) {
    try {
        config_from_json(json);
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "no error";
}

const char* const every_construct = R"(#Equalizer 1.1 ascii
global { EQ_WINDOW_IATTR_HINT_FULLSCREEN ON }
server { connection { hostname "h" type RSP }
config { name "all" latency 2 attributes { eye_base 0.05 }
  appNode { host "a" connection { hostname "a" } attributes { thread_model ASYNC }
    pipe { name "p" device 1 port 0 attributes { hint_thread OFF }
      window { viewport [ 10 20 640 480 ] channel { name "c1" viewport [ 0 0 .5 1 ] } }
      window { viewport [ .1 .2 .3 .4 ] channel { name "c2" attributes { hint_statistics FASTEST } } } } }
  observer { name "o" focus_mode fixed }
  layout { name "L" view { name "V" observer 0 mode STEREO viewport [ 0 0 1 1 ]
    wall { bottom_left [ -1 -1 -1 ] bottom_right [ 1 -1 -1 ] top_left [ -1 1 -1 ] type HMD } } }
  canvas { name "C" layout "L" layout OFF
    projection { origin [ 0 0 0 ] distance 3 fov [ 54 40 ] hpr [ 50 0 0 ] }
    swapbarrier { name "s" NV_group 1 NV_barrier 0 }
    segment { name "S" channel "c1" viewport [ 0 0 1 1 ] eye [ LEFT ] } }
  compound { name "root" channel ( canvas 0 segment 0 layout "L" view 0 ) task [ ]
    buffer [ COLOR DEPTH ] eye [ LEFT RIGHT ] viewport [ 0 0 1 1 ] range [ 0 0.3333333333333333 ]
    period 2 phase 1 pixel [ 0 0 2 1 ] subpixel [ 1 2 ] zoom [ 2 2 ] compositing radix_k 3
    attributes { stereo_mode PASSIVE }
    load_equalizer { mode DB damping 0.9 boundary [ 2 2 ] } tile_equalizer { size [ 4 4 ] }
    compound { channel "c2" outputframe { name "f" buffer [ COLOR ] viewport [ 0 0 1 .5 ] type texture zoom [ 1 1 ] } }
    inputframe { name "f" } } } })";

TEST(ConfigJson, EveryConstructSurvivesTextToJsonToModel) {
    const ConfigFile file = parse_config(every_construct, "all.eqc");
    const std::string json = to_json(file);
    const ConfigFile back = config_from_json(json);
    EXPECT_EQ(back, file);
    EXPECT_EQ(to_json(back), json);
}

TEST(ConfigJson, ProtoRoundTripIsTheIdentity) {
    const ConfigFile file = parse_config(every_construct, "all.eqc");
    EXPECT_EQ(from_proto(to_proto(file)), file);
}

TEST(ConfigJson, UsesProtoFieldNamesAndEnumNames) {
    const ConfigFile file = parse_config(
        "server { config { compound { channel \"c\" task [ CLEAR DRAW ] range [ 0 .5 ] } } }",
        "t.eqc");
    EXPECT_EQ(to_json(file),
              R"({"configs":[{"compounds":[{"channel_name":"c","tasks":{"values":["TASK_CLEAR",)"
              R"("TASK_DRAW"]},"range":{"end":0.5}}]}]})");
}

TEST(ConfigJson, NegativeZeroIsWrittenAsZeroSoTheJsonIsAFixedPoint) {
    const ConfigFile file =
        parse_config("server { config { compound { viewport [ -0 0 1 1 ] } } }", "t.eqc");
    const std::string json = to_json(file);
    EXPECT_EQ(json, R"({"configs":[{"compounds":[{"viewport":{"w":1,"h":1}}]}]})");
    EXPECT_EQ(to_json(config_from_json(json)), json);
}

TEST(ConfigJson, EmptyTaskSetDiffersFromInheritedTasks) {
    const ConfigFile empty = config_from_json(R"({"configs":[{"compounds":[{"tasks":{}}]}]})");
    ASSERT_TRUE(empty.configs[0].compounds[0].tasks.has_value());
    EXPECT_TRUE(empty.configs[0].compounds[0].tasks->empty());
    const ConfigFile inherited = config_from_json(R"({"configs":[{"compounds":[{}]}]})");
    EXPECT_FALSE(inherited.configs[0].compounds[0].tasks.has_value());
}

TEST(ConfigJson, PixelWindowViewportIsExplicit) {
    const ConfigFile file = config_from_json(
        R"({"configs":[{"nodes":[{"pipes":[{"windows":[{"pixel_viewport":{"w":640,"h":480}}]}]}]}]})");
    EXPECT_EQ(file.configs[0].nodes[0].pipes[0].windows[0].viewport,
              WindowViewport(PixelViewport{0, 0, 640, 480}));
}

TEST(ConfigJson, PixelViewportTheTextFormWouldReadAsFractionsIsRejected) {
    EXPECT_EQ(error_of(R"({"configs":[{"nodes":[{"pipes":[{"windows":[{"pixel_viewport":)"
                       R"({"w":1,"h":1}}]}]}]}]})"),
              "configs[0].nodes[0].pipes[0].windows[0].pixel_viewport: values of at most 1 read "
              "as fractions in the text form; use viewport");
}

TEST(ConfigJson, FractionViewportTheTextFormWouldReadAsPixelsIsRejected) {
    EXPECT_EQ(error_of(R"({"configs":[{"nodes":[{"pipes":[{"windows":[{"channels":[)"
                       R"({"viewport":{"w":1.5,"h":1}}]}]}]}]}]})"),
              "configs[0].nodes[0].pipes[0].windows[0].channels[0].viewport: a value above 1 "
              "reads as pixels in the text form; use pixel_viewport");
}

TEST(ConfigJson, UnknownFieldIsRejected) {
    const std::string error = error_of(R"({"configs":[{"compoundz":[]}]})");
    EXPECT_NE(error.find("invalid config JSON: "), std::string::npos) << error;
    EXPECT_NE(error.find("compoundz"), std::string::npos) << error;
}

TEST(ConfigJson, MalformedJsonIsRejected) {
    EXPECT_EQ(error_of("{").rfind("invalid config JSON: ", 0), 0u) << error_of("{");
}

TEST(ConfigJson, UnspecifiedTaskNamesTheFieldPath) {
    EXPECT_EQ(error_of(R"({"configs":[{"compounds":[{"children":[{"tasks":{"values":[)"
                       R"("TASK_DRAW","TASK_UNSPECIFIED"]}}]}]}]})"),
              "configs[0].compounds[0].children[0].tasks.values[1]: task unspecified; expected "
              "one of: TASK_CLEAR, TASK_DRAW, TASK_ASSEMBLE, TASK_READBACK");
}

TEST(ConfigJson, MissingWallCornerNamesTheFieldPath) {
    EXPECT_EQ(error_of(R"({"configs":[{"canvases":[{"wall":{"bottom_left":{},"top_left":{},)"
                       R"("type":"WALL_TYPE_FIXED"}}]}]})"),
              "configs[0].canvases[0].wall.bottom_right: missing wall corner");
}

TEST(ConfigJson, UnspecifiedEqualizerKindNamesTheFieldPath) {
    EXPECT_EQ(error_of(R"({"configs":[{"compounds":[{"equalizers":[{}]}]}]})"),
              "configs[0].compounds[0].equalizers[0].kind: equalizer kind unspecified");
}

TEST(ConfigJson, ElementsRememberTheirFieldPath) {
    const ConfigFile file =
        config_from_json(R"({"configs":[{"compounds":[{},{"children":[{"channel_name":"x"}]}]}]})");
    const Compound& child = file.configs[0].compounds[1].children[0];
    EXPECT_EQ(child.where.file, "configs[0].compounds[1].children[0]");
    EXPECT_EQ(child.channel_where.file, "configs[0].compounds[1].children[0].channel_name");
}

TEST(ConfigJson, SettingUnknownToItsBlockIsRejected) {
    EXPECT_EQ(error_of(R"({"configs":[{"nodes":[{"pipes":[{"windows":[{"attributes":[)"
                       R"({"name":"hint_colour","value":"ON"}]}]}]}]}]})"),
              "configs[0].nodes[0].pipes[0].windows[0].attributes[0].name: unknown window "
              "setting \"hint_colour\"; expected one of: hint_stereo, hint_doublebuffer, "
              "hint_fullscreen, hint_decoration, hint_swapsync, hint_drawable, hint_statistics, "
              "hint_screensaver, hint_grab_pointer, hint_core_profile, hint_opengl_major, "
              "hint_opengl_minor, planes_color, planes_alpha, planes_depth, planes_stencil, "
              "planes_accum, planes_accum_alpha, planes_samples");
}

TEST(ConfigJson, SettingValueMustBeOneCanonicalValue) {
    EXPECT_EQ(error_of(R"({"global":[{"name":"EQ_WINDOW_IATTR_HINT_FULLSCREEN",)"
                       R"("value":"ON } compound {"}]})"),
              "global[0].value: \"ON } compound {\" is not one value (a string, a "
              "character, a number, a word or [ words ]) in its canonical form");
}

TEST(ConfigJson, EqualizerWithoutSettingsRefusesAttributes) {
    EXPECT_EQ(error_of(R"({"configs":[{"compounds":[{"equalizers":[{"kind":"EQUALIZER_KIND_VIEW",)"
                       R"("attributes":[{"name":"mode","value":"2D"}]}]}]}]})"),
              "configs[0].compounds[0].equalizers[0].attributes[0].name: unknown equalizer "
              "setting \"mode\"; expected none");
}

TEST(ConfigJson, TileSizeListBelongsInItsField) {
    EXPECT_EQ(error_of(R"({"configs":[{"compounds":[{"equalizers":[{"kind":"EQUALIZER_KIND_TILE",)"
                       R"("attributes":[{"name":"size","value":"[ 4 4 ]"}]}]}]}]})"),
              "configs[0].compounds[0].equalizers[0].attributes[0].value: a tile size [ w h ] "
              "belongs in tile_size");
}

TEST(ConfigJson, NameWithALineBreakIsRejected) {
    EXPECT_EQ(error_of(R"({"configs":[{"layouts":[{"name":"two\nlines"}]}]})"),
              "configs[0].layouts[0].name: a name cannot hold a line break");
}

TEST(ConfigJson, VersionMustBeAWordOrANumber) {
    EXPECT_EQ(error_of(R"({"version":"1.1 ascii"})"),
              "version: version \"1.1 ascii\" is not a word or a number");
    EXPECT_EQ(config_from_json(R"({"version":"1.2"})").version, "1.2");
}

}  // namespace
}  // namespace tessera::core
