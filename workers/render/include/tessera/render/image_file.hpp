// Images to files with OpenImageIO: the destination's color as PNG (or any
// format OIIO writes, by extension), its depth as a single-channel float EXR.
#pragma once

#include <filesystem>

#include "tessera/composite/image.hpp"

namespace tessera::render {

// Writes the RGBA8 color, top row first as files expect. Throws
// std::runtime_error with OIIO's message.
void write_color(const composite::Image& image, const std::filesystem::path& file);

// Writes the float depth as one channel "Z". Throws std::runtime_error,
// std::invalid_argument when the image has no depth.
void write_depth(const composite::Image& image, const std::filesystem::path& file);

// Reads a color file back as RGBA8, rows bottom-up (for tests and tools).
composite::Image read_color(const std::filesystem::path& file);

}  // namespace tessera::render
