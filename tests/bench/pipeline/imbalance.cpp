#include "imbalance.hpp"

#include <algorithm>
#include <vector>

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

std::optional<std::uint64_t> first_within(const std::map<std::uint64_t, FrameRecord>& frames,
                                          std::size_t channels, double bound) {
    for (const auto& [number, frame] : frames) {
        const auto ratio = imbalance(frame, channels);
        if (ratio && *ratio <= bound) return number - frames.begin()->first;
    }
    return std::nullopt;
}

namespace {

std::vector<double> last_ratios(const std::map<std::uint64_t, FrameRecord>& frames,
                                std::size_t channels, std::size_t count) {
    std::vector<double> ratios;
    for (auto it = frames.rbegin(); it != frames.rend() && ratios.size() < count; ++it) {
        if (const auto ratio = imbalance(it->second, channels)) ratios.push_back(*ratio);
    }
    return ratios;
}

}  // namespace

namespace {

double median_of(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    const std::size_t n = values.size();
    return n % 2 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
}

}  // namespace

std::optional<double> split_imbalance(const std::map<std::uint64_t, FrameRecord>& frames,
                                      std::size_t channels, std::size_t count) {
    std::map<std::string, std::vector<double>> draws;
    std::size_t seen = 0;
    for (auto it = frames.rbegin(); it != frames.rend() && seen < count; ++it, ++seen) {
        for (const auto& [channel, seconds] : it->second.channel_draw) {
            draws[channel].push_back(seconds);
        }
    }
    if (draws.size() != channels || channels == 0) return std::nullopt;
    double slowest = 0, fastest = 0;
    bool first = true;
    for (const auto& [channel, times] : draws) {
        const double m = median_of(times);
        slowest = first ? m : std::max(slowest, m);
        fastest = first ? m : std::min(fastest, m);
        first = false;
    }
    if (!(fastest > 0)) return std::nullopt;
    return slowest / fastest;
}

std::optional<double> final_median_imbalance(const std::map<std::uint64_t, FrameRecord>& frames,
                                             std::size_t channels, std::size_t count) {
    auto ratios = last_ratios(frames, channels, count);
    if (ratios.empty()) return std::nullopt;
    return median_of(std::move(ratios));
}

std::optional<double> final_imbalance(const std::map<std::uint64_t, FrameRecord>& frames,
                                      std::size_t channels, std::size_t count) {
    const auto ratios = last_ratios(frames, channels, count);
    if (ratios.empty()) return std::nullopt;
    double sum = 0;
    for (const double r : ratios) sum += r;
    return sum / double(ratios.size());
}

std::map<std::string, double> draw_spread(const std::map<std::uint64_t, FrameRecord>& frames,
                                          std::size_t count) {
    std::map<std::string, std::pair<double, double>> extremes;  // fastest, slowest
    std::size_t seen = 0;
    for (auto it = frames.rbegin(); it != frames.rend() && seen < count; ++it, ++seen) {
        for (const auto& [channel, seconds] : it->second.channel_draw) {
            const auto [at, fresh] = extremes.try_emplace(channel, seconds, seconds);
            if (fresh) continue;
            at->second.first = std::min(at->second.first, seconds);
            at->second.second = std::max(at->second.second, seconds);
        }
    }
    std::map<std::string, double> spread;
    for (const auto& [channel, range] : extremes) {
        if (range.first > 0) spread[channel] = range.second / range.first;
    }
    return spread;
}

}  // namespace tessera::bench
