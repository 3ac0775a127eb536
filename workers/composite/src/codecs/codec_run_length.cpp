#include "tessera/composite/codec_run_length.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

#include "codecs/codec_kinds.hpp"

namespace tessera::composite::run_length {

namespace {

constexpr std::size_t max_literal = 128;
constexpr std::size_t min_run = 3;
constexpr std::size_t max_run = 130;
constexpr std::uint8_t run_bias = 125;
constexpr std::uint64_t ones = 0x0101010101010101ull;

// next_run() reads byte k of a loaded word as the byte at offset k.
static_assert(std::endian::native == std::endian::little, "run-length scan assumes little-endian");

std::uint64_t load64(const std::uint8_t* at) {
    std::uint64_t v;
    std::memcpy(&v, at, sizeof v);
    return v;
}

// The first i in [from, limit) where three equal bytes start, else limit.
// Noise has few runs, so eight positions are tested at once: a zero byte
// of (b[i] ^ b[i+1]) | (b[i+1] ^ b[i+2]) marks a run of three, and the
// lowest zero byte of a word is found exactly by the borrow trick.
std::size_t next_run(const std::uint8_t* b, std::size_t from, std::size_t limit,
                     std::size_t count) {
    std::size_t i = from;
    while (i < limit && i + 10 <= count) {
        const std::uint64_t w0 = load64(b + i), w1 = load64(b + i + 1), w2 = load64(b + i + 2);
        const std::uint64_t x = (w0 ^ w1) | (w1 ^ w2);
        const std::uint64_t zero = (x - ones) & ~x & (ones << 7);
        if (zero != 0) {
            return std::min(limit, i + static_cast<std::size_t>(std::countr_zero(zero)) / 8);
        }
        i += 8;
    }
    while (i < limit && !(i + 2 < count && b[i] == b[i + 1] && b[i] == b[i + 2])) ++i;
    return std::min(i, limit);
}

}  // namespace

void encode(const std::uint8_t* first, std::size_t count, std::size_t stride,
            std::vector<std::uint8_t>& out) {
    if (stride != 1) {
        // Gathering the component first costs one pass and lets the scan
        // below run over contiguous bytes.
        std::vector<std::uint8_t> component(count);
        for (std::size_t i = 0; i < count; ++i) component[i] = first[i * stride];
        encode(component.data(), count, 1, out);
        return;
    }
    const std::uint8_t* b = first;
    const auto run_starts = [&](std::size_t i) {
        return i + 2 < count && b[i] == b[i + 1] && b[i] == b[i + 2];
    };
    out.reserve(out.size() + max_encoded_size(count));
    std::size_t i = 0;
    while (i < count) {
        if (run_starts(i)) {
            const std::uint8_t value = b[i];
            std::size_t run = min_run;
            const std::uint64_t pattern = value * ones;
            while (i + run + 8 <= count && run + 8 <= max_run && load64(b + i + run) == pattern) {
                run += 8;
            }
            while (i + run < count && run < max_run && b[i + run] == value) ++run;
            out.push_back(static_cast<std::uint8_t>(run + run_bias));
            out.push_back(value);
            i += run;
            continue;
        }
        const std::size_t start = i;
        i = next_run(b, start + 1, std::min(count, start + max_literal), count);
        out.push_back(static_cast<std::uint8_t>(i - start - 1));
        out.insert(out.end(), b + start, b + i);
    }
}

void decode(std::span<const std::uint8_t> in, std::uint8_t* first, std::size_t count,
            std::size_t stride, std::string_view codec) {
    std::size_t pos = 0;
    std::size_t written = 0;
    while (written < count) {
        if (pos >= in.size()) {
            codec_fail(codec, "decode",
                       "run-length stream ends after " + std::to_string(written) +
                           " bytes, expected " + std::to_string(count));
        }
        const std::uint8_t control = in[pos++];
        const bool run = control >= max_literal;
        const std::size_t length = run ? std::size_t{control} - run_bias : std::size_t{control} + 1;
        if (length > count - written) {
            codec_fail(codec, "decode",
                       "run-length token of " + std::to_string(length) + " bytes at offset " +
                           std::to_string(pos - 1) + " overruns the plane: " +
                           std::to_string(count - written) + " bytes left");
        }
        const std::size_t needs = run ? 1 : length;
        if (needs > in.size() - pos) {
            codec_fail(codec, "decode",
                       "run-length stream truncated at offset " + std::to_string(pos) +
                           ": token needs " + std::to_string(needs) + " bytes, got " +
                           std::to_string(in.size() - pos));
        }
        std::uint8_t* to = first + written * stride;
        if (run) {
            const std::uint8_t value = in[pos++];
            for (std::size_t j = 0; j < length; ++j) to[j * stride] = value;
        } else {
            for (std::size_t j = 0; j < length; ++j) to[j * stride] = in[pos + j];
            pos += length;
        }
        written += length;
    }
    if (pos != in.size()) {
        codec_fail(codec, "decode",
                   "run-length stream has " + std::to_string(in.size() - pos) +
                       " trailing bytes after the plane's " + std::to_string(count));
    }
}

}  // namespace tessera::composite::run_length
