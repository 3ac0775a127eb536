// What accuracy costs in time: every codec setting on a rendered-looking
// 1280x1024 color frame and its depth plane, timed for encode and decode,
// with the transfer of its compressed bytes over 1 and 10 GbE, against the
// error it leaves. Writes accuracy_vs_time.json (for the plot script) and
// accuracy_vs_time.md.
//
// Times are single-thread CPU time, best of --repeats runs: the figure a
// quiet core would give, and stable on a loaded machine where wall time
// is not.
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../../unit/composite/codec_frames.hpp"

namespace {

using namespace tessera::composite;

struct Link {
    const char* name;
    double bits_per_second;
};
constexpr Link links[] = {{"1 GbE", 1e9}, {"10 GbE", 10e9}};

const char* const color_specs[] = {"raw",     "rle",     "lz4",     "zstd:1",
                                   "zstd:3",  "zstd:9",  "zstd:19", "jpeg:50",
                                   "jpeg:75", "jpeg:90", "jpeg:95", "jpeg:100"};
const char* const depth_specs[] = {
    "depth32+raw", "depth32+rle",    "depth32+lz4", "depth32+zstd:3", "depth24+rle",
    "depth24+lz4", "depth24+zstd:3", "depth16+rle", "depth16+lz4",    "depth16+zstd:3"};

double thread_cpu_ms() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

double best_ms(int repeats, const std::function<void()>& run) {
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < repeats; ++i) {
        const double start = thread_cpu_ms();
        run();
        best = std::min(best, thread_cpu_ms() - start);
    }
    return best;
}

struct Row {
    std::string codec;
    std::string plane;
    bool lossless;
    std::size_t raw_bytes;
    std::size_t encoded_bytes;
    double encode_ms;
    double decode_ms;
    // Color: PSNR over RGB in dB (infinite when exact) and the largest
    // error in 8-bit levels. Depth: the largest error in units of the range.
    double psnr_db;
    double max_error;

    double frame_ms(const Link& link) const {
        return encode_ms + decode_ms +
               static_cast<double>(encoded_bytes) * 8.0 / link.bits_per_second * 1e3;
    }
};

Row measure(const std::string& spec, const PlaneView& plane, int repeats) {
    const auto codec = make_codec(parse_codec_spec(spec));
    std::vector<std::uint8_t> encoded = codec->encode(plane);
    std::vector<std::uint8_t> decoded(plane.pixels.size());
    const double encode_ms = best_ms(repeats, [&] { encoded = codec->encode(plane); });
    const double decode_ms =
        best_ms(repeats, [&] { codec->decode(encoded, plane.shape, decoded); });
    Row row{spec,
            std::string(to_string(plane.shape.format)),
            codec->lossless(),
            plane.pixels.size(),
            encoded.size(),
            encode_ms,
            decode_ms,
            0,
            0};
    if (plane.shape.format == PlaneFormat::rgba8) {
        row.psnr_db = frames::psnr_rgb(plane.pixels, decoded);
        row.max_error = frames::max_abs_error(plane.pixels, decoded);
    } else {
        row.psnr_db = std::numeric_limits<double>::quiet_NaN();
        row.max_error = frames::max_depth_error(frames::depth_values(plane.pixels),
                                                frames::depth_values(decoded));
    }
    return row;
}

nlohmann::json to_json(const Row& r) {
    nlohmann::json j = {{"codec", r.codec},
                        {"plane", r.plane},
                        {"lossless", r.lossless},
                        {"raw_bytes", r.raw_bytes},
                        {"encoded_bytes", r.encoded_bytes},
                        {"encode_ms", r.encode_ms},
                        {"decode_ms", r.decode_ms},
                        {"max_error", r.max_error}};
    // JSON has no infinity: an exact color round trip has no PSNR figure.
    j["psnr_db"] = std::isfinite(r.psnr_db) ? nlohmann::json(r.psnr_db) : nlohmann::json(nullptr);
    for (const Link& link : links) j["frame_ms"][link.name] = r.frame_ms(link);
    return j;
}

std::string fixed(double v, int digits) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
}

std::string markdown(const std::vector<Row>& color, const std::vector<Row>& depth, std::uint32_t w,
                     std::uint32_t h, int repeats) {
    std::string md;
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    md += "# What accuracy costs in time\n\n";
    md += "Each codec setting on a rendered-looking " + size +
          " frame (smooth shading, hard edges, a gradient background, +-2 levels of noise on "
          "geometry) and its float32 depth plane (shaded spheres and a receding ground plane on a "
          "cleared background). Generated by `tessera-bench-accuracy` "
          "(tests/bench/accuracy_vs_time).\n\n";
    md += "Encode and decode are single-thread CPU time, best of " + std::to_string(repeats) +
          " runs. Time per frame = encode + transfer of the compressed bytes + decode, at 1 GbE "
          "(1e9 bit/s) and 10 GbE (1e10 bit/s) with no protocol overhead.\n\n";
    const auto header = [&](const char* error_columns) {
        std::string s =
            "| codec | lossless | compressed (KiB) | ratio | encode (ms) | decode (ms) | ";
        for (const Link& link : links) s += std::string("frame @ ") + link.name + " (ms) | ";
        s += error_columns;
        s += "\n|---|---|--:|--:|--:|--:|";
        for (std::size_t i = 0; i < std::size(links); ++i) s += "--:|";
        return s;
    };
    const auto common = [&](const Row& r) {
        std::string s =
            "| `" + r.codec + "` | " + (r.lossless ? "yes" : "no") + " | " +
            fixed(static_cast<double>(r.encoded_bytes) / 1024.0, 1) + " | " +
            fixed(static_cast<double>(r.raw_bytes) / static_cast<double>(r.encoded_bytes), 2) +
            " | " + fixed(r.encode_ms, 2) + " | " + fixed(r.decode_ms, 2) + " | ";
        for (const Link& link : links) s += fixed(r.frame_ms(link), 2) + " | ";
        return s;
    };
    md += "## Color, rgba8 " + size + " (" +
          fixed(static_cast<double>(color.front().raw_bytes) / 1048576.0, 1) + " MiB raw)\n\n";
    md += header("PSNR RGB (dB) | max error (levels) |") + "--:|--:|\n";
    for (const Row& r : color) {
        md += common(r) + (std::isfinite(r.psnr_db) ? fixed(r.psnr_db, 2) : "exact") + " | " +
              fixed(r.max_error, 0) + " |\n";
    }
    md += "\n## Depth, float32 " + size + " (" +
          fixed(static_cast<double>(depth.front().raw_bytes) / 1048576.0, 1) + " MiB raw)\n\n";
    md += header("max error (units of the depth range) |") + "--:|\n";
    for (const Row& r : depth) {
        char err[32];
        std::snprintf(err, sizeof err, "%.3g", r.max_error);
        md += common(r) + (r.max_error == 0 ? std::string("exact") : std::string(err)) + " |\n";
    }
    md +=
        "\n24-bit depth comes back exact on this frame, whose window depth is all above 0.5: "
        "there float32 steps by 2^-24, no finer than the quantizer's 1 / (2^24 - 1), so "
        "rounding the decoded value to float32 undoes the quantization. Nearer depth (below "
        "0.5) keeps the stated bound of one quantizer step.\n\n"
        "![time per frame against error](accuracy_vs_time.png)\n";
    return md;
}

bool write_file(const std::filesystem::path& path, const std::string& text) {
    std::ofstream out(path);
    out << text;
    if (!out.flush()) {
        std::fprintf(stderr, "tessera-bench-accuracy: cannot write %s\n", path.c_str());
        return false;
    }
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Times every codec setting against the error it leaves."};
    std::string out_dir = TESSERA_BENCH_OUT_DIR;
    int repeats = 5;
    std::uint32_t width = 1280, height = 1024;
    app.add_option("--out", out_dir, "where accuracy_vs_time.{json,md} go")->capture_default_str();
    app.add_option("--repeats", repeats, "runs of each encode and decode; the best counts")
        ->check(CLI::Range(1, 1000))
        ->capture_default_str();
    app.add_option("--width", width)->check(CLI::Range(1, 16384))->capture_default_str();
    app.add_option("--height", height)->check(CLI::Range(1, 16384))->capture_default_str();
    CLI11_PARSE(app, argc, argv);

    const auto color_pixels = frames::rendered_color(width, height);
    const auto depth_pixels = frames::depth_bytes(frames::rendered_depth(width, height));
    const PlaneView color{{PlaneFormat::rgba8, width, height}, color_pixels};
    const PlaneView depth{{PlaneFormat::depth32f, width, height}, depth_pixels};

    std::vector<Row> color_rows, depth_rows;
    nlohmann::json json = {{"width", width}, {"height", height}, {"repeats", repeats}};
    for (const char* spec : color_specs) {
        color_rows.push_back(measure(spec, color, repeats));
        json["rows"].push_back(to_json(color_rows.back()));
        std::fprintf(stderr, "%-16s %8.2f ms encode %8.2f ms decode\n", spec,
                     color_rows.back().encode_ms, color_rows.back().decode_ms);
    }
    for (const char* spec : depth_specs) {
        depth_rows.push_back(measure(spec, depth, repeats));
        json["rows"].push_back(to_json(depth_rows.back()));
        std::fprintf(stderr, "%-16s %8.2f ms encode %8.2f ms decode\n", spec,
                     depth_rows.back().encode_ms, depth_rows.back().decode_ms);
    }

    const std::filesystem::path dir = out_dir;
    std::filesystem::create_directories(dir);
    if (!write_file(dir / "accuracy_vs_time.json", json.dump(2) + "\n") ||
        !write_file(dir / "accuracy_vs_time.md",
                    markdown(color_rows, depth_rows, width, height, repeats))) {
        return 1;
    }
    std::printf("%s\n%s\n", (dir / "accuracy_vs_time.json").c_str(),
                (dir / "accuracy_vs_time.md").c_str());
    return 0;
}
