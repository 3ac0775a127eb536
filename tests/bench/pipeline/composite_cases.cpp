#include "composite_cases.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "sort_last_config.hpp"

namespace tessera::bench {

namespace {

bool on_path(const std::string& program) {
    const char* path = std::getenv("PATH");
    if (!path) return false;
    std::string rest = path;
    for (std::size_t start = 0; start <= rest.size();) {
        const std::size_t end = std::min(rest.find(':', start), rest.size());
        const std::filesystem::path candidate =
            std::filesystem::path(rest.substr(start, end - start)) / program;
        if (::access(candidate.c_str(), X_OK) == 0) return true;
        start = end + 1;
    }
    return false;
}

// The argument quoted for /bin/sh.
std::string quoted(const std::string& text) {
    std::string out = "'";
    for (const char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

}  // namespace

std::string composite_config(const CompositeCase& c) {
    return support::sort_last_config(
        {c.schedule, c.participants, c.width, c.height, c.op == "depth" ? "COLOR DEPTH" : "COLOR"});
}

std::string composite_scene(const CompositeCase& c) {
    nlohmann::json scene;
    scene["name"] = "composite-" + c.op + "-" + c.density;
    scene["synthetic_coverage"] = c.density;
    if (c.op == "alpha") {
        // A volume: what sort-last blends back to front (translucent meshes
        // are refused there, their ranges interleave in depth). The
        // synthetic backend draws its pattern whatever the volume holds.
        scene["background"] = {0.1, 0.1, 0.1};
        scene["volumes"] = {
            {{"dimensions", {8, 8, 8}},
             {"transfer_function",
              {{"color", {{0, 0, 0, 0}, {255, 1, 1, 1}}}, {"opacity", {{0, 0}, {255, 0.5}}}}}}};
    } else {
        scene["background"] = {0, 0, 0.2};
        scene["meshes"] = {{{"triangles", 200}}};
    }
    return scene.dump();
}

double memcpy_bandwidth(std::size_t bytes) {
    std::vector<unsigned char> from(bytes, 1), to(bytes, 0);
    double best = 0;
    for (int i = 0; i < 5; ++i) {
        const auto start = std::chrono::steady_clock::now();
        std::memcpy(to.data(), from.data(), bytes);
        const auto seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        // Touch the copy so that it is not optimized away.
        from[std::size_t(i)] = to[bytes - 1 - std::size_t(i)];
        best = std::max(best, static_cast<double>(bytes) / seconds);
    }
    return best;
}

std::optional<double> icet_frame_ms(const std::filesystem::path& script,
                                    const std::filesystem::path& build_dir, const CompositeCase& c,
                                    std::string& why) {
    if (!std::filesystem::exists(script)) {
        why = script.string() + " is not there";
        return std::nullopt;
    }
    if (!on_path("mpirun")) {
        why = "no mpirun on PATH (Debian: openmpi-bin libopenmpi-dev)";
        return std::nullopt;
    }
    const std::string strategy = c.schedule == "binary_swap" ? "bswapfold" : "radixk";
    const std::string command =
        quoted(script.string()) + " --build-dir " + quoted(build_dir.string()) + " --np " +
        std::to_string(c.participants) + " --width " + std::to_string(c.width) + " --height " +
        std::to_string(c.height) + " --op " + c.op + " --density " + c.density + " --strategy " +
        strategy + " --frames 40 --seed 7 2>&1";
    std::unique_ptr<FILE, int (*)(FILE*)> pipe(::popen(command.c_str(), "r"), ::pclose);
    if (!pipe) {
        why = "cannot run " + command;
        return std::nullopt;
    }
    std::string out;
    std::array<char, 4096> buffer{};
    while (const std::size_t n = std::fread(buffer.data(), 1, buffer.size(), pipe.get())) {
        out.append(buffer.data(), n);
    }
    const int status = ::pclose(pipe.release());
    if (status != 0) {
        why = "icet-timing failed (status " + std::to_string(status) +
              "): " + out.substr(out.size() > 400 ? out.size() - 400 : 0);
        return std::nullopt;
    }
    const std::size_t line = out.rfind('{');
    try {
        return nlohmann::json::parse(out.substr(line)).at("frame_ms").get<double>();
    } catch (const std::exception& e) {
        why = std::string("icet-timing printed no frame time: ") + e.what();
        return std::nullopt;
    }
}

}  // namespace tessera::bench
