// The configs of the Equalizer distribution: each plans, or the planner
// refuses it by place with UnsupportedError; nothing else may happen.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "equalizer_corpus.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/planner.hpp"

namespace tessera::core {
namespace {

namespace fs = std::filesystem;

TEST(CorpusPlan, EveryEqualizerConfigPlansOrIsRefusedAsUnsupported) {
    const fs::path corpus = support::equalizer_corpus();
    if (!fs::exists(corpus)) GTEST_SKIP() << "no corpus at " << corpus;
    int total = 0;
    int planned = 0;
    for (const auto& entry : fs::directory_iterator(corpus)) {
        if (entry.path().extension() != ".eqc") continue;
        ++total;
        const std::string name = entry.path().filename().string();
        std::ifstream file(entry.path(), std::ios::binary);
        std::stringstream text;
        text << file.rdbuf();
        try {
            const FramePlan plan = plan_frame(parse_config(text.str(), name), {});
            EXPECT_FALSE(plan.channels.empty()) << name << " plans no task";
            ++planned;
        } catch (const UnsupportedError& error) {
            std::cout << "  unsupported " << error.what() << '\n';
        } catch (const std::exception& error) {
            ADD_FAILURE() << name << ": " << error.what();
        }
    }
    std::cout << planned << " of " << total << " Equalizer configs plan\n";
    RecordProperty("planned", planned);
    EXPECT_EQ(total, 101);
    // Those left out use pixel, subpixel, zoom or the DFR, monitor or tile
    // equalizer; all the rest must plan.
    EXPECT_GE(planned, 88);
}

}  // namespace
}  // namespace tessera::core
