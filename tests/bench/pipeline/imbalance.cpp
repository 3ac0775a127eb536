#include "imbalance.hpp"

#include <algorithm>

namespace tessera::bench {

std::optional<double> imbalance(const FrameRecord& frame, std::size_t channels) {
    if (frame.channel_draw.size() != channels || channels == 0) return std::nullopt;
    double slowest = 0, fastest = 0;
    bool first = true;
    for (const auto& [channel, seconds] : frame.channel_draw) {
        slowest = first ? seconds : std::max(slowest, seconds);
        fastest = first ? seconds : std::min(fastest, seconds);
        first = false;
    }
    if (!(fastest > 0)) return std::nullopt;
    return slowest / fastest;
}

std::optional<std::uint64_t> frames_to_converge(const std::map<std::uint64_t, FrameRecord>& frames,
                                                std::size_t channels, double bound) {
    if (frames.empty()) return std::nullopt;
    std::optional<std::uint64_t> since;
    for (const auto& [number, frame] : frames) {
        const auto ratio = imbalance(frame, channels);
        if (ratio && *ratio <= bound) {
            if (!since) since = number;
        } else {
            since.reset();
        }
    }
    if (!since) return std::nullopt;
    return *since - frames.begin()->first;
}

std::optional<double> final_imbalance(const std::map<std::uint64_t, FrameRecord>& frames,
                                      std::size_t channels, std::size_t count) {
    double sum = 0;
    std::size_t used = 0;
    for (auto it = frames.rbegin(); it != frames.rend() && used < count; ++it) {
        if (const auto ratio = imbalance(it->second, channels)) {
            sum += *ratio;
            ++used;
        }
    }
    if (used == 0) return std::nullopt;
    return sum / double(used);
}

}  // namespace tessera::bench
