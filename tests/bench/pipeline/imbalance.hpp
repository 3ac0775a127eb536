// How evenly a frame's draw work is spread over its channels, and when a
// load equalizer reached an even spread: the load equalizer benchmark's
// figures, from the frames a session finished.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "session_run.hpp"

namespace tessera::bench {

// The slowest channel's draw time over the fastest's, or nothing when not
// all `channels` drew or one took no time (no ratio to speak of).
std::optional<double> imbalance(const FrameRecord& frame, std::size_t channels);

// Frames from the first one seen until the first frame from which every
// later frame's imbalance is at most `bound`; nothing when the last frame's
// is not.
std::optional<std::uint64_t> frames_to_converge(const std::map<std::uint64_t, FrameRecord>& frames,
                                                std::size_t channels, double bound);

// The first frame whose imbalance is at most `bound`, counted from the
// first frame seen; nothing when there is none.
std::optional<std::uint64_t> first_within(const std::map<std::uint64_t, FrameRecord>& frames,
                                          std::size_t channels, double bound);

// The mean imbalance of the last `count` frames that have one; nothing when
// none has.
std::optional<double> final_imbalance(const std::map<std::uint64_t, FrameRecord>& frames,
                                      std::size_t channels, std::size_t count);

// Their median: on a shared machine a draw preempted by another process
// makes one frame's ratio jump, which moves the mean but not the median.
std::optional<double> final_median_imbalance(const std::map<std::uint64_t, FrameRecord>& frames,
                                             std::size_t channels, std::size_t count);

// How even the splits themselves are: each channel's median draw over the
// last `count` frames, the slowest channel's over the fastest's. A frame's
// own ratio also carries every preemption of one draw by the machine (see
// draw_spread); a channel's median over frames does not, while a split
// that gives one channel more work moves its median. Nothing when not all
// `channels` drew in those frames or a median is no time.
std::optional<double> split_imbalance(const std::map<std::uint64_t, FrameRecord>& frames,
                                      std::size_t channels, std::size_t count);

// Per channel, its slowest draw over its fastest in the last `count`
// frames. With splits that stay where they are (static ones, a nearly
// static camera) every frame repeats the same draws, so this is how much
// the machine alone moves a draw's time: a floor under the imbalance that
// any equalizer can hold there.
std::map<std::string, double> draw_spread(const std::map<std::uint64_t, FrameRecord>& frames,
                                          std::size_t count);

}  // namespace tessera::bench
