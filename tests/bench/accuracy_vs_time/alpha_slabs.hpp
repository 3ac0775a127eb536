// What alpha precision costs over the slabs of a DB compound: N translucent
// rgba8 slabs (what each channel of a volume or translucent-mesh DB reads
// back) composited back to front, against the exact composite of the same
// inputs in double precision. Once in one pass (direct send: every slab
// goes to the channel that composites it), and as a tree of pairs whose
// partial images travel in the frames' color format between rounds (binary
// swap, radix-k, a compound tree of DB nodes): rgba8 rounds at every level.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace tessera::bench {

struct AlphaSlabsRow {
    int slabs;
    std::string schedule;      // "one pass" or "tree of pairs"
    std::string accumulation;  // rgba8 (every over rounds) or float32
    std::string carried_as;    // the partial images' color format between rounds
    double composite_ms;       // single-thread CPU time of the whole composite
    int max_error;             // in 8-bit levels, against the exact composite rounded once
    double psnr_db;            // over RGB; infinite when exact
};

// Slab counts 2, 4, ... 64 on a width x height frame; fixed seed.
std::vector<AlphaSlabsRow> measure_alpha_slabs(std::uint32_t width, std::uint32_t height,
                                               int repeats);

nlohmann::json to_json(const AlphaSlabsRow& row);
std::string markdown(const std::vector<AlphaSlabsRow>& rows, std::uint32_t width,
                     std::uint32_t height);

}  // namespace tessera::bench
