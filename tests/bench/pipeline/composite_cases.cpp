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

namespace tessera::bench {

namespace {

std::string edge(int i, int n) {
    if (i == 0) return "0";
    if (i == n) return "1";
    return std::to_string(static_cast<double>(i) / n);
}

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
    if (c.participants < 1) throw std::invalid_argument("composite case: no participants");
    const std::string size = std::to_string(c.width) + " " + std::to_string(c.height);
    std::string text = "#Equalizer 1.1 ascii\n# compositing bench: " + c.schedule + ", " +
                       std::to_string(c.participants) + " channels\nserver { config {\n";
    for (int i = 1; i <= c.participants; ++i) {
        const std::string n = std::to_string(i);
        text += std::string(i == 1 ? "appNode" : "node") + " { name \"node" + n +
                "\" pipe { name \"pipe1\" window { name \"window" + n + "\" viewport [ 0 0 " +
                size + " ] channel { name \"channel" + n + "\" } } } }\n";
    }
    text +=
        "observer {} layout { view { observer 0 } }\n"
        "canvas { layout 0 wall { bottom_left [ -.64 -.512 -1 ] bottom_right [ .64 -.512 -1 ] "
        "top_left [ -.64 .512 -1 ] } segment { channel \"channel1\" } }\n"
        "compound { channel ( segment 0 view 0 ) buffer [ " +
        std::string(c.op == "depth" ? "COLOR DEPTH" : "COLOR") + " ]\n";
    if (c.participants > 1) text += "compositing " + c.schedule + "\n";
    for (int i = 0; i < c.participants; ++i) {
        text += "compound { ";
        if (i > 0) text += "channel \"channel" + std::to_string(i + 1) + "\" ";
        text += "range [ " + edge(i, c.participants) + " " + edge(i + 1, c.participants) + " ] }\n";
    }
    return text + "} } }\n";
}

std::string composite_scene(const CompositeCase& c) {
    nlohmann::json scene;
    scene["name"] = "composite-" + c.op + "-" + c.density;
    scene["synthetic_coverage"] = c.density;
    if (c.op == "alpha") {
        scene["background"] = {0.1, 0.1, 0.1};
        scene["effects"] = {"transparency"};
        scene["meshes"] = {{{"triangles", 200}, {"opacity", 0.5}}};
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
