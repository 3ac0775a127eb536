// Where the Equalizer distribution's 101 sample configs, the compatibility
// corpus, are: TESSERA_EQUALIZER_CONFIGS when set, else equalizer-configs in
// the shared folder beside the checkout (TESSERA_SHARED_DIR, which the test
// targets define). Tests that need it skip, saying where they looked, when
// it is not there: a clean clone's tests pass without it. And the configs
// of tests with one case per config: the checkout's samples, then the
// corpus's.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace tessera::support {

inline std::filesystem::path equalizer_corpus() {
    if (const char* set = std::getenv("TESSERA_EQUALIZER_CONFIGS"); set && *set) return set;
    return std::filesystem::path(TESSERA_SHARED_DIR) / "equalizer-configs";
}

// The checkout's sample configs.
inline std::filesystem::path sample_configs() {
    return std::filesystem::path(TESSERA_SOURCE_DIR) / "configs";
}

// The .eqc files in `dir`, sorted; none where it is no folder.
inline std::vector<std::filesystem::path> eqc_files(const std::filesystem::path& dir) {
    std::vector<std::filesystem::path> out;
    if (!std::filesystem::is_directory(dir)) return out;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        if (entry.is_regular_file() && entry.path().extension() == ".eqc") {
            out.push_back(entry.path());
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

// The samples, then the corpus's configs where it is there.
inline std::vector<std::filesystem::path> samples_and_corpus() {
    std::vector<std::filesystem::path> out = eqc_files(sample_configs());
    const auto corpus = eqc_files(equalizer_corpus());
    out.insert(out.end(), corpus.begin(), corpus.end());
    return out;
}

// A config's test name: sample_<stem> or equalizer_<stem>, in letters,
// digits and '_'.
inline std::string config_test_name(const std::filesystem::path& config) {
    std::string name = (config.parent_path() == sample_configs() ? "sample_" : "equalizer_") +
                       config.stem().string();
    for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    }
    return name;
}

}  // namespace tessera::support
