// Where the Equalizer distribution's 101 sample configs, the compatibility
// corpus, are: TESSERA_EQUALIZER_CONFIGS when set, else equalizer-configs in
// the shared folder beside the checkout (TESSERA_SHARED_DIR, which the test
// targets define). Tests that need it skip, saying where they looked, when
// it is not there: a clean clone's tests pass without it.
#pragma once

#include <cstdlib>
#include <filesystem>

namespace tessera::support {

inline std::filesystem::path equalizer_corpus() {
    if (const char* set = std::getenv("TESSERA_EQUALIZER_CONFIGS"); set && *set) return set;
    return std::filesystem::path(TESSERA_SHARED_DIR) / "equalizer-configs";
}

}  // namespace tessera::support
