// The planner: config + frame request → FramePlan. A pure, deterministic
// function; the same config and request give the same plan, task for task.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "tessera/core/config.hpp"
#include "tessera/core/frame_plan.hpp"

namespace tessera::core {

// The application's camera, turned into a view matrix with look_at.
struct Camera {
    Vec3 position{0, 0, 0};
    Vec3 focal_point{0, 0, -1};
    Vec3 view_up{0, 1, 0};
};

enum class Axis : std::uint8_t { x, y, z };

// Where the data of a sort-last range lives, so that alpha compositing can
// order ranges back to front: range [a b] is the slab a..b of `bounds` along
// `axis`. The default is the scene loader's normalized model, the cube
// [-0.5, 0.5]^3, sliced along z as volume renderers slice.
struct DataLayout {
    Vec3 min{-.5, -.5, -.5};
    Vec3 max{.5, .5, .5};
    Axis axis = Axis::z;
};

// An equalizer's current split of one compound's children, child by child:
// viewports (2D, HORIZONTAL, VERTICAL) or ranges (DB), relative to the
// compound, as the compound's `viewport` / `range` attributes are.
struct EqualizerSplit {
    std::vector<Viewport> viewports;
    std::vector<Range> ranges;
};

struct PlanRequest {
    std::uint64_t frame = 0;
    std::optional<Camera> camera;  // unset: the identity view
    double near = .1;              // Equalizer's default near and far planes
    double far = 100;
    // The observer's tracked head (column-major): it carries the eyes, and
    // head-mounted walls (`type HMD`) with them. Identity: untracked.
    Matrix4 head{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    // Set: every window is this many pixels (w, h; x, y ignored), whatever
    // the config says.
    std::optional<PixelViewport> window;
    // The screen of every pipe. A window viewport in fractions is a fraction
    // of it; a window without a viewport fills it. 1920x1200 is the WUXGA
    // panel most of Equalizer's sample configs were written for.
    PixelViewport screen{0, 0, 1920, 1200};
    // Keyed by compound_path() of the equalizer's compound; a compound with
    // an equalizer and no entry gets the equalizer's initial even split.
    std::map<std::string, EqualizerSplit> splits;
    // A view equalizer's usage of leaf compounds, keyed by compound_path():
    // 0 takes the compound out of the frame (no task, and its output frames
    // leave the inputs that name them), more weights it in its load
    // equalizer. A compound with no entry is used whole.
    std::map<std::string, double> usage;
    DataLayout data;
    // Every channel draws this fraction of its width and height, in the
    // lower left of where it would draw at full resolution, its window
    // keeping its size: an interactive frame at a lower resolution. 0 < s <= 1.
    double resolution_scale = 1;
    // Drawn at the session's interactive quality; the plan says so.
    bool interactive = false;
    // Every frame read back carries depth as well as the buffers its config
    // gives, and so does what a destination assembles: for effects that
    // work on the composited frame's depth. How frames composite stays as
    // the config's buffers say (a COLOR frame of a range still blends).
    bool destination_depth = false;
};

// A compound's stable name within its config: the index of its root
// compound, then the child index at each level, joined by '/': "0", "0/1/0".
// The compounds the planner adds for view/segment destinations that no
// compound names continue the root numbering after the config's own.
std::string compound_path(std::span<const int> indices);

// Whether the compound at `path` is the one at `root` or below it.
bool compound_within(const std::string& path, const std::string& root);

// Plans one frame of `config`. Throws ConfigError naming the place of a
// fault (unknown channel, frame without producer, …), UnsupportedError for
// what the planner does not plan yet, std::invalid_argument for a request
// that does not fit the config (a split with the wrong number of children).
FramePlan plan_frame(const Config& config, const PlanRequest& request);

// Plans the file's first config, the one an Equalizer server runs.
FramePlan plan_frame(const ConfigFile& file, const PlanRequest& request);

}  // namespace tessera::core
