// The sample configs of configs/ and the 101 example configs of the
// Equalizer distribution: each parses, validates, and survives the text and
// JSON forms unchanged.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "equalizer_corpus.hpp"
#include "tessera/core/config_error.hpp"
#include "tessera/core/config_json.hpp"
#include "tessera/core/parse.hpp"
#include "tessera/core/print.hpp"
#include "tessera/core/validate.hpp"

namespace tessera::core {
namespace {

namespace fs = std::filesystem;

const fs::path equalizer_dir = support::equalizer_corpus();
constexpr std::size_t equalizer_config_count = 101;

using support::eqc_files;

std::string read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

// Faults of the Equalizer examples themselves. Equalizer logs and ignores
// an input frame without a matching output frame; 2-pipe.all.eqc has two
// monitor compounds waiting on a frame "mon" that nothing produces.
const std::map<std::string, std::vector<std::string>> known_faults = {
    {"2-pipe.all.eqc",
     {"2-pipe.all.eqc:171:17: input frame \"mon\" has no matching output frame (output frames "
      "of this compound tree: frame.buffer)",
      "2-pipe.all.eqc:196:17: input frame \"mon\" has no matching output frame (output frames "
      "of this compound tree: frame.buffer)"}}};

std::vector<std::string> expected_faults(const fs::path& path) {
    if (path.parent_path() != equalizer_dir) return {};
    const auto found = known_faults.find(path.filename().string());
    return found == known_faults.end() ? std::vector<std::string>{} : found->second;
}

TEST(EqualizerCorpus, AllHundredAndOneConfigsParse) {
    if (!fs::exists(equalizer_dir)) GTEST_SKIP() << "no corpus at " << equalizer_dir;
    const std::vector<fs::path> files = eqc_files(equalizer_dir);
    ASSERT_EQ(files.size(), equalizer_config_count) << "corpus folder " << equalizer_dir;
    std::size_t parsed = 0;
    for (const fs::path& path : files) {
        try {
            parse_config(read(path), path.filename().string());
            ++parsed;
        } catch (const ConfigError& e) {
            ADD_FAILURE() << e.what();
        }
    }
    std::cout << parsed << " of " << files.size() << " Equalizer configs parse\n";
    EXPECT_EQ(parsed, equalizer_config_count);
}

TEST(EqualizerCorpus, KnownFaultsNameConfigsOfTheCorpus) {
    if (!fs::exists(equalizer_dir)) GTEST_SKIP() << "no corpus at " << equalizer_dir;
    for (const auto& [name, faults] : known_faults)
        EXPECT_TRUE(fs::exists(equalizer_dir / name)) << name;
}

class CorpusConfig : public ::testing::TestWithParam<fs::path> {
protected:
    ConfigFile parsed() const {
        return parse_config(read(GetParam()), GetParam().filename().string());
    }
};

TEST_P(CorpusConfig, Parses) { EXPECT_NO_THROW(parsed()); }

TEST_P(CorpusConfig, ValidatesWithOnlyItsKnownFaults) {
    std::vector<std::string> faults;
    for (const ConfigError& e : validation_errors(parsed())) faults.push_back(e.what());
    EXPECT_EQ(faults, expected_faults(GetParam()));
}

TEST_P(CorpusConfig, TextToModelToTextToModelIsTheIdentity) {
    const ConfigFile file = parsed();
    const std::string text = print_config(file);
    const ConfigFile back = parse_config(text, "printed.eqc");
    EXPECT_EQ(back, file);
    EXPECT_EQ(print_config(back), text);
}

TEST_P(CorpusConfig, JsonToModelToJsonIsTheIdentity) {
    const ConfigFile file = parsed();
    const std::string json = to_json(file);
    const ConfigFile back = config_from_json(json);
    EXPECT_EQ(back, file);
    EXPECT_EQ(to_json(back), json);
}

INSTANTIATE_TEST_SUITE_P(Configs, CorpusConfig, ::testing::ValuesIn(support::samples_and_corpus()),
                         [](const auto& info) { return support::config_test_name(info.param); });

}  // namespace
}  // namespace tessera::core
