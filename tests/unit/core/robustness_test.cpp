// The config attribute `robustness` (robustness.cpp): Equalizer's values,
// its default, and a clear error for any other.
#include "tessera/core/robustness.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"

namespace tessera::core {
namespace {

using ::testing::HasSubstr;

Config config_with(const std::string& attributes) {
    return parse_config(R"(#Equalizer 1.1 ascii
server { config {
  )" + attributes + R"(
  appNode { pipe { window { viewport [ 0 0 64 64 ] channel { name "c" } } } }
  compound { channel "c" }
} }
)",
                        "r.eqc")
        .configs.front();
}

TEST(Robustness, OnUnlessTheConfigSaysOff) {
    EXPECT_EQ(robustness(config_with("")), Robustness::on) << "Equalizer's default";
    EXPECT_EQ(robustness(config_with("attributes { robustness ON }")), Robustness::on);
    EXPECT_EQ(robustness(config_with("attributes { robustness AUTO }")), Robustness::on);
    EXPECT_EQ(robustness(config_with("attributes { robustness OFF }")), Robustness::off);
}

TEST(Robustness, AnotherValueIsRefusedWhereItIsWritten) {
    const Config config = config_with("attributes { robustness 3 }");
    try {
        (void)robustness(config);
        FAIL() << "robustness 3 accepted";
    } catch (const ConfigError& e) {
        EXPECT_THAT(e.what(), HasSubstr("r.eqc:3:"));
        EXPECT_THAT(e.message(), HasSubstr("robustness 3: expected ON, OFF or AUTO"));
    }
}

}  // namespace
}  // namespace tessera::core
