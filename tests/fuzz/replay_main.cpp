// Drives one harness's LLVMFuzzerTestOneInput without libFuzzer, so the
// harnesses run under AddressSanitizer and UBSan with any compiler: every
// file of a seed corpus, then seeded random mutations of them. The same
// seed gives the same inputs on every machine (std::mt19937 is specified).
//
//   tessera-fuzz-replay-<decoder> <corpus dir> [--mutations N] [--seed S]
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

// Values that sit on the edges decoders check: zero, one, powers of two
// and their neighbours, the largest of each width.
constexpr std::array<std::uint64_t, 14> interesting = {
    0, 1, 2, 3, 16, 127, 128, 255, 256, 65535, 65536, 0x7fffffff, 0xffffffff, ~std::uint64_t{0}};

void store(Bytes& b, std::size_t at, std::uint64_t value, std::size_t width) {
    for (std::size_t i = 0; i < width && at + i < b.size(); ++i) {
        b[at + i] = static_cast<std::uint8_t>(value >> (8 * i));
    }
}

class Mutator {
public:
    explicit Mutator(std::uint32_t seed) : rng_(seed) {}

    Bytes mutate(const std::vector<Bytes>& corpus) {
        Bytes b = corpus[below(corpus.size())];
        const std::size_t steps = 1 + below(4);
        for (std::size_t s = 0; s < steps; ++s) step(b, corpus);
        // Most inputs keep their length fields true to their size, as a
        // structure-aware fuzzer would, so mutations reach the payload
        // decoders rather than stopping at the header's length check.
        if (below(4) != 0) {
            fix_length(b, 0);
            fix_length(b, 24);  // the inner encoding of a depth plane
        }
        return b;
    }

private:
    static void fix_length(Bytes& b, std::size_t header) {
        constexpr std::uint8_t magic[] = {'T', 'S', 'P', 'L'};
        if (b.size() >= header + 24 &&
            std::equal(magic, magic + 4, b.begin() + static_cast<std::ptrdiff_t>(header))) {
            store(b, header + 16, b.size() - header - 24, 8);
        }
    }

    std::size_t below(std::size_t n) {
        return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_);
    }

    std::uint64_t value() { return below(2) ? interesting[below(interesting.size())] : rng_(); }

    void step(Bytes& b, const std::vector<Bytes>& corpus) {
        switch (below(10)) {
            case 0:  // flip one bit
                if (!b.empty()) b[below(b.size())] ^= static_cast<std::uint8_t>(1u << below(8));
                break;
            case 1:  // set one byte
                if (!b.empty()) b[below(b.size())] = static_cast<std::uint8_t>(value());
                break;
            case 2:  // truncate
                b.resize(below(b.size() + 1));
                break;
            case 3: {  // insert random bytes
                const std::size_t at = below(b.size() + 1);
                Bytes extra(1 + below(16));
                for (auto& x : extra) x = static_cast<std::uint8_t>(rng_());
                b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), extra.begin(), extra.end());
                break;
            }
            case 4: {  // delete a range
                if (b.empty()) break;
                const std::size_t at = below(b.size());
                const std::size_t n = std::min(b.size() - at, 1 + below(32));
                b.erase(b.begin() + static_cast<std::ptrdiff_t>(at),
                        b.begin() + static_cast<std::ptrdiff_t>(at + n));
                break;
            }
            case 5:  // corrupt the payload size, the length field every decoder trusts least
                store(b, 16, below(2) ? value() : b.size() - 24 + below(3) - 1, 8);
                break;
            case 6:  // corrupt width or height
                store(b, below(2) ? 8 : 12, value(), 4);
                break;
            case 7:  // corrupt codec, format or detail byte
                if (b.size() > 7)
                    b[5 + below(3)] = static_cast<std::uint8_t>(below(2) ? below(8) : rng_());
                break;
            case 8:  // corrupt a length-like field inside the payload (tables, nested headers)
                if (b.size() > 24) store(b, 24 + below(b.size() - 24), value(), below(2) ? 4 : 8);
                break;
            case 9: {  // splice in a piece of another input
                const Bytes& other = corpus[below(corpus.size())];
                if (other.empty()) break;
                const std::size_t from = below(other.size());
                const std::size_t n = std::min(other.size() - from, 1 + below(64));
                const std::size_t at = below(b.size() + 1);
                b.insert(b.begin() + static_cast<std::ptrdiff_t>(at),
                         other.begin() + static_cast<std::ptrdiff_t>(from),
                         other.begin() + static_cast<std::ptrdiff_t>(from + n));
                break;
            }
        }
    }

    std::mt19937 rng_;
};

int usage(const char* self) {
    std::fprintf(stderr, "usage: %s <corpus dir> [--mutations N] [--seed S]\n", self);
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) return usage(argv[0]);
    const std::filesystem::path dir = argv[1];
    unsigned long mutations = 10000;
    unsigned long seed = 1;
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        if (i + 1 >= argc) return usage(argv[0]);
        if (arg == "--mutations") {
            mutations = std::stoul(argv[++i]);
        } else if (arg == "--seed") {
            seed = std::stoul(argv[++i]);
        } else {
            return usage(argv[0]);
        }
    }

    std::vector<std::filesystem::path> files;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
        if (entry.is_regular_file()) files.push_back(entry.path());
    }
    if (ec || files.empty()) {
        std::fprintf(stderr, "%s: no seed files in %s%s%s\n", argv[0], dir.c_str(), ec ? ": " : "",
                     ec ? ec.message().c_str() : "");
        return 1;
    }
    // Directory order differs between file systems; the run must not.
    std::sort(files.begin(), files.end());
    std::vector<Bytes> corpus;
    for (const auto& file : files) {
        std::ifstream in(file, std::ios::binary);
        corpus.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
        LLVMFuzzerTestOneInput(corpus.back().data(), corpus.back().size());
    }

    Mutator mutator(static_cast<std::uint32_t>(seed));
    for (unsigned long i = 0; i < mutations; ++i) {
        const Bytes input = mutator.mutate(corpus);
        LLVMFuzzerTestOneInput(input.data(), input.size());
    }
    std::printf("%s: %zu seeds and %lu mutations (seed %lu) ran clean\n", argv[0], corpus.size(),
                mutations, seed);
    return 0;
}
