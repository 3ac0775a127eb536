// The .eqc of a sort-last compound on n channels, for the tests and benches
// that run every schedule: n nodes of one pipe and window each, child i on
// channel i + 1 drawing the i-th of equal data ranges, composited into
// channel1 under `compositing`, its frames carrying `buffers`. Without
// `destination_draws`, channel1 only composites and the children are on
// channels 2 to n + 1, as in configs/volume-DB-alpha.eqc.
#pragma once

#include <stdexcept>
#include <string>

namespace tessera::support {

struct SortLastConfig {
    std::string compositing = "direct_send";  // the attribute's value, "radix_k 3" included
    int participants = 2;
    int width = 1280;
    int height = 1024;
    std::string buffers = "COLOR DEPTH";  // or "COLOR": alpha compositing
    bool destination_draws = true;
};

inline std::string sort_last_config(const SortLastConfig& c) {
    if (c.participants < 1) throw std::invalid_argument("sort_last_config: no participants");
    const int n = c.participants;
    // Range edges 0 and 1 exactly, and one shared edge between neighbours.
    const auto edge = [n](int i) {
        if (i == 0) return std::string("0");
        if (i == n) return std::string("1");
        return std::to_string(static_cast<double>(i) / n);
    };
    const std::string size = std::to_string(c.width) + " " + std::to_string(c.height);
    std::string text = "#Equalizer 1.1 ascii\n# sort-last: " + c.compositing + ", " +
                       std::to_string(n) + " channels\nserver { config {\n";
    const int first = c.destination_draws ? 0 : 1;  // channel index of child 0, less 1
    for (int i = 1; i <= n + first; ++i) {
        const std::string k = std::to_string(i);
        text += std::string(i == 1 ? "appNode" : "node") + " { name \"node" + k +
                "\" pipe { name \"pipe1\" window { name \"window" + k + "\" viewport [ 0 0 " +
                size + " ] channel { name \"channel" + k + "\" } } } }\n";
    }
    text += "observer {} layout { view { observer 0 } }\n"
            "canvas { layout 0 wall { bottom_left [ -.64 -.512 -1 ] bottom_right [ .64 -.512 -1 ] "
            "top_left [ -.64 .512 -1 ] } segment { channel \"channel1\" } }\n"
            "compound { channel ( segment 0 view 0 ) buffer [ " +
            c.buffers + " ]\n";
    if (n > 1) text += "compositing " + c.compositing + "\n";
    for (int i = 0; i < n; ++i) {
        text += "compound { ";
        if (i + first > 0) text += "channel \"channel" + std::to_string(i + first + 1) + "\" ";
        text += "range [ " + edge(i) + " " + edge(i + 1) + " ] }\n";
    }
    return text + "} } }\n";
}

}  // namespace tessera::support
