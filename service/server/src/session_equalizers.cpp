// A session's equalizers after each frame: the load equalizers' splits, the
// framerate equalizers' pace and the view equalizers' usage, from the
// frame's measured times, for the frames planned next.
#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <utility>

#include "tessera/server/session.hpp"

namespace tessera::server {

namespace {

std::string split_text(const core::EqualizerSplit& split) {
    std::string text;
    for (const auto& v : split.viewports) {
        text += fmt::format("{}[{} {} {} {}]", text.empty() ? "" : " ", v.x, v.y, v.w, v.h);
    }
    for (const auto& r : split.ranges) {
        text += fmt::format("{}[{} {}]", text.empty() ? "" : " ", r.start, r.end);
    }
    return text;
}

}  // namespace

void Session::equalize(const FrameUnderWay& frame, std::span<const core::TaskTime> draws,
                       std::span<const core::TaskTime> busy, std::span<const core::TaskTime> loads,
                       v1::FrameReportSummary& summary) {
    const core::FramePlan& plan = frame.plan;
    // Times that do not fit the plan (a report of another build) leave each
    // equalizer as it was; the frame itself is fine.
    try {
        auto equalized = core::equalize_splits(setup_.config.configs.front(), plan, draws, splits_,
                                               load_history_, frame.usage);
        splits_ = std::move(equalized.splits);
        load_history_ = std::move(equalized.history);
    } catch (const std::invalid_argument&) {
    }
    for (auto& equalizer : framerate_) {
        try {
            equalizer.measure(plan, busy);
        } catch (const std::invalid_argument&) {
        }
    }
    for (auto& equalizer : view_) {
        try {
            equalizer.measure(plan, loads);
        } catch (const std::invalid_argument&) {
        }
    }
    if (!view_.empty()) usage_ = core::usage_of(view_);
    for (const auto& [path, u] : usage_) (*summary.mutable_usage())[path] = u;
    for (const auto& [path, split] : splits_) (*summary.mutable_splits())[path] = split_text(split);
}

}  // namespace tessera::server
