#include "tessera/core/frame_plan_json.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

const char* const two_node_db = R"(#Equalizer 1.1 ascii
server { config {
  appNode { name "n1" pipe { name "p1" window { name "w1" viewport [ 0 0 64 48 ]
            channel { name "c1" } } } }
  node { name "n2" pipe { name "p2" window { name "w2" viewport [ 0 0 64 48 ]
            channel { name "c2" } } } }
  compound { channel "c1" buffer [ COLOR DEPTH ]
    compound { range [ 0 .5 ] }
    compound { channel "c2" range [ .5 1 ] outputframe {} }
    inputframe { name "frame.c2" } } } })";

nlohmann::json planned_json(unsigned frame) {
    PlanRequest request;
    request.frame = frame;
    return nlohmann::json::parse(
        frame_plan_json(plan_frame(parse_config(two_node_db, "j.eqc"), request)));
}

TEST(FramePlanJson, HasTheDocumentedShape) {
    const auto json = planned_json(7);
    EXPECT_EQ(json["frame"], 7);
    ASSERT_EQ(json["channels"].size(), 2u);
    const auto& c2 = json["channels"][1];
    EXPECT_EQ(c2["channel"], "c2");
    EXPECT_EQ(c2["node"], "n2");
    EXPECT_EQ(c2["pipe"], "p2");
    EXPECT_EQ(c2["window"], "w2");
    const auto& readback = c2["tasks"][2];
    EXPECT_EQ(readback["task"], "readback");
    EXPECT_EQ(readback["pixel_viewport"], nlohmann::json::array({0, 0, 64, 48}));
    EXPECT_EQ(readback["destination_viewport"], nlohmann::json::array({0, 0, 64, 48}));
    EXPECT_EQ(readback["frustum"].size(), 6u);
    EXPECT_EQ(readback["range"], nlohmann::json::array({.5, 1}));
    EXPECT_EQ(readback["eye"], "cyclop");
    EXPECT_EQ(readback["buffers"], nlohmann::json::array({"color", "depth"}));
    EXPECT_EQ(readback["output_frame"], "frame.c2");
    EXPECT_EQ(readback["view_matrix"].size(), 16u);
}

TEST(FramePlanJson, AssembleListsItsInputFramesWithSourceOpAndOrder) {
    const auto json = planned_json(0);
    const auto& tasks = json["channels"][0]["tasks"];
    const auto& assemble = tasks[tasks.size() - 1];
    EXPECT_EQ(assemble["task"], "assemble");
    ASSERT_EQ(assemble["input_frames"].size(), 1u);
    const auto& input = assemble["input_frames"][0];
    EXPECT_EQ(input["name"], "frame.c2");
    EXPECT_EQ(input["from"], "c2");
    EXPECT_EQ(input["op"], "depth");
    EXPECT_EQ(input["order"], 0);
}

TEST(FramePlanJson, IndentOnlyChangesLayout) {
    const FramePlan plan = plan_frame(parse_config(two_node_db, "j.eqc"), {});
    EXPECT_EQ(nlohmann::json::parse(frame_plan_json(plan, 2)),
              nlohmann::json::parse(frame_plan_json(plan)));
}

TEST(FramePlanJson, NamesOfEnums) {
    EXPECT_STREQ(task_name(TaskKind::assemble), "assemble");
    EXPECT_STREQ(op_name(CompositeOp::alpha), "alpha");
    EXPECT_STREQ(eye_name(Eye::right), "right");
}

}  // namespace
}  // namespace tessera::core
