// `tessera-worker compatibility`: how far each config of a folder (the
// Equalizer distribution's samples) gets: parsed, planned with its draw
// tasks, and rendered, frames 0 and 1 with an image for every destination,
// on the synthetic backend; or where and why it was refused.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tessera::render {

struct CompatibilityRow {
    std::string config;  // the file's name
    enum class Outcome { rendered, unsupported, refused } outcome = Outcome::refused;
    int draws = 0;         // draw tasks in frame 0's plan
    int destinations = 0;  // destinations in it
    std::string reason;    // unsupported or refused: the error, with its place
};

// Every .eqc of `folder`, in name order, with `scene` (a scene file).
std::vector<CompatibilityRow> check_compatibility(const std::filesystem::path& folder,
                                                  const std::filesystem::path& scene);

// The rows as a Markdown page: the counts, then a table of every config.
std::string compatibility_markdown(const std::vector<CompatibilityRow>& rows,
                                   const std::string& command);

}  // namespace tessera::render
