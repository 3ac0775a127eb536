#include "tessera/render/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "eye_pairs.hpp"
#include "pipe_thread.hpp"
#include "tessera/composite/alpha_composite.hpp"
#include "tessera/composite/ambient_occlusion.hpp"
#include "tessera/composite/depth_composite.hpp"
#include "tessera/composite/flatten.hpp"
#include "tessera/composite/roi.hpp"
#include "tessera/composite/sparse_image.hpp"
#include "tessera/composite/tile_assembly.hpp"
#include "tessera/core/frustum.hpp"
#include "tessera/render/image_pool.hpp"
#include "tessera/render/window.hpp"

namespace tessera::render {
namespace {

using core::ChannelPlan;
using core::CompositeOp;
using core::PlanTask;
using core::TaskKind;

// A frame waits at most this long for its inputs; a correct plan never
// comes near it (a frame of the largest test scene takes seconds), so
// reaching it means a producer failed or the routing is circular.
constexpr auto input_timeout = std::chrono::seconds(120);

// A pipe that stopped because the frame failed elsewhere: another pipe, or
// the exchange given up from outside.
class GaveUp : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

std::string place(const ChannelPlan& channel, std::size_t task) {
    return "channel " + channel.channel + " task " + std::to_string(task);
}

// The frustum of all of a destination's frame, `size` pixels, for `eye`:
// that of a draw into it, widened from the part it draws to the whole.
core::PlanFrustum destination_frustum(const core::FramePlan& plan, int destination, core::Eye eye,
                                      const core::PixelViewport& size) {
    for (const auto& channel : plan.channels) {
        for (const auto& task : channel.tasks) {
            if (task.kind == TaskKind::draw && task.destination == destination && task.eye == eye &&
                !task.destination_viewport.empty()) {
                return task.destination_viewport == size
                           ? task.frustum
                           : core::sub_frustum(task.frustum, task.destination_viewport, size);
            }
        }
    }
    throw std::runtime_error("destination " + plan.destinations[std::size_t(destination)].channel +
                             ": no draw of the frame to take its frustum from");
}

}  // namespace

struct Pipeline::Impl {
    std::shared_ptr<const SceneData> scene;
    Backend backend;
    bool destination_depth = true;
    InteractiveQuality interactive;
    // Buffers of readbacks and assembled regions, kept from frame to frame;
    // shared by the pipe threads.
    ImagePool scratch;
    // The destructor resets every window on its own thread; the map itself
    // goes before the threads do.
    std::map<std::string, std::unique_ptr<PipeThread>> pipes;
    std::map<std::string, std::unique_ptr<Window>> windows;  // touched only on their pipe's thread

    static std::string pipe_key(const ChannelPlan& c) { return c.node + "/" + c.pipe; }
    static std::string window_key(const ChannelPlan& c) { return pipe_key(c) + "/" + c.window; }

    // A window whose plan asks for other color planes than it has is made
    // again: what it drew in the old ones is no use to the new plan.
    Window& window_of(const ChannelPlan& c) {
        auto& w = windows[window_key(c)];
        if (w && w->planes() != c.planes_color) w.reset();
        if (!w)
            w = std::make_unique<Window>(backend, c.window_size, scene, c.window, c.planes_color);
        return *w;
    }

    void assemble(Window& window, const PlanTask& task, const FrameExchange& exchange);
    void run_pipe(const core::FramePlan& plan, const std::vector<const ChannelPlan*>& channels,
                  FrameExchange& exchange, const OutputSink& sink, const OutputMemory& memory,
                  std::vector<TaskStatistics>& stats, std::vector<DestinationImage>& shown);
    DestinationImage show(const core::FramePlan& plan, int destination, const ChannelPlan& channel,
                          core::Eye eye, const OutputMemory& memory);

    // What a read of `shape` goes into: memory lent for sending (`task`
    // the readback's index, none for a destination's image), else buffers
    // of earlier frames.
    composite::Image read_buffers(const OutputMemory& memory, const ChannelPlan& channel,
                                  std::optional<std::size_t> task, const ImageShape& shape) {
        if (memory) {
            if (auto lent = memory(channel, task, shape)) return std::move(*lent);
        }
        return scratch.take(shape);
    }
    // Buffers of earlier frames with `from`'s shape (viewport, format,
    // clear value, region of interest), their pixels as they were.
    composite::Image take_like(const composite::Image& from) {
        composite::Image image = scratch.take(from.color.size(), from.depth.size());
        image.viewport = from.viewport;
        image.color_format = from.color_format;
        image.premultiplied = from.premultiplied;
        image.roi = from.roi;
        image.clear = from.clear;
        image.color.resize(from.color.size());
        image.depth.resize(from.depth.size());
        return image;
    }
};

// The destination's pixels as they are now: the windows have one color
// buffer, so each eye's image is taken before the next eye draws.
DestinationImage Pipeline::Impl::show(const core::FramePlan& plan, int destination,
                                      const ChannelPlan& channel, core::Eye eye,
                                      const OutputMemory& memory) {
    const core::Destination& d = plan.destinations[std::size_t(destination)];
    const Scene& s = scene->scene();
    // Ambient occlusion darkens the composited frame by its depth.
    const bool occlusion =
        s.effects.has(Effect::ambient_occlusion) && (!plan.interactive || interactive.effects);
    // The depth the destination image carries, and the depth it is taken
    // with: the occlusion's, dropped after it unless carried.
    const bool carried =
        destination_depth &&
        std::any_of(channel.tasks.begin(), channel.tasks.end(), [](const PlanTask& t) {
            return t.buffers.has(core::Buffer::depth) ||
                   std::any_of(
                       t.input_frames.begin(), t.input_frames.end(),
                       [](const core::FrameInput& in) { return in.op == CompositeOp::depth; });
        });
    const bool depth = carried || occlusion;
    const auto pv = d.pixel_viewport.empty() ? d.size : d.pixel_viewport;
    Window& window = window_of(channel);
    const auto start = std::chrono::steady_clock::now();
    const core::PixelViewport at{0, 0, pv.w, pv.h};
    // Shown and streamed as rgba8 whatever the window's planes: rounded
    // once, as a window of 8-bit planes rounds its one draw.
    constexpr auto shown_format = composite::ColorFormat::rgba8;
    DestinationImage shown{
        destination, eye,
        window.capture(pv, at, depth, shown_format,
                       read_buffers(memory, channel, std::nullopt,
                                    window.capture_shape(pv, at, depth, shown_format)))};
    if (occlusion) {
        const auto& a = s.effect.ambient_occlusion;
        // Its rows split over the machine's cores: the frame is done when
        // its destinations are.
        const int threads = int(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
        composite::ambient_occlusion(shown.image, destination_frustum(plan, destination, eye, at),
                                     {a.radius, a.kernel_size, a.bias, a.blur}, threads);
        shown.ambient_occlusion = true;
        if (!carried) shown.image.depth = {};
    }
    if (!s.opaque()) composite::flatten(shown.image, s.background);
    shown.fxaa = window.finish(shown.image);
    shown.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return shown;
}

void Pipeline::Impl::assemble(Window& window, const PlanTask& task, const FrameExchange& exchange) {
    if (task.input_frames.empty()) return;
    // Depth frames composite by it; tiles carry it where the plan asks for
    // the destination's depth (PlanRequest::destination_depth).
    bool depth = false;
    // Color tiles that lie whole inside the channel, apart from every other
    // input, are what the window shows there: each goes straight in. Only
    // the pixels the other inputs cover are read, composited and put back: a
    // direct-send tile is a fraction of the window.
    std::vector<std::shared_ptr<const composite::Image>> frames;
    // Depth frames that came as their active pixels alone are composited
    // as they came: `sparse` holds them, `frames` null there.
    std::vector<std::shared_ptr<const composite::SparseImage>> sparse;
    std::vector<core::PixelViewport> viewports;
    std::vector<bool> straight;
    core::PixelViewport touched;
    for (const auto& in : task.input_frames) {
        auto active = in.op == CompositeOp::depth ? exchange.sparse(in, task.eye) : nullptr;
        frames.push_back(active ? nullptr : exchange.share(in, task.eye));
        viewports.push_back(active ? active->viewport : frames.back()->viewport);
        const bool has_depth = active ? active->depth : frames.back()->has_depth();
        depth = depth || in.op == CompositeOp::depth || has_depth;
        sparse.push_back(std::move(active));
        const auto region = composite::intersect(viewports.back(), task.destination_viewport);
        straight.push_back(in.op == CompositeOp::tile && !has_depth && region == viewports.back());
        if (straight.back() || region.empty()) continue;
        touched = touched.empty() ? region : composite::unite(touched, region);
    }
    for (std::size_t i = 0; i < frames.size(); ++i) {
        if (straight[i] && !composite::intersect(viewports[i], touched).empty()) {
            // Overlapping inputs composite in the order given, all in one image.
            std::fill(straight.begin(), straight.end(), false);
            for (const auto& viewport : viewports) {
                const auto region = composite::intersect(viewport, task.destination_viewport);
                if (!region.empty())
                    touched = touched.empty() ? region : composite::unite(touched, region);
            }
            break;
        }
    }
    auto to_window = [&](const core::PixelViewport& v) {
        return core::PixelViewport{v.x + task.pixel_viewport.x - task.destination_viewport.x,
                                   v.y + task.pixel_viewport.y - task.destination_viewport.y, v.w,
                                   v.h};
    };
    // After the composited region: apart from it, so the order is free.
    auto place_straight = [&] {
        for (std::size_t i = 0; i < frames.size(); ++i) {
            if (straight[i]) window.replace(to_window(frames[i]->viewport), frames[i]);
        }
    };
    if (touched.empty()) {
        place_straight();
        return;
    }
    const core::PixelViewport in_window = to_window(touched);
    // Composited at the precision of the window's planes, which the plan
    // makes float where slabs blend. Half floats, not the single floats a
    // GL window holds: the blend copies and clears the image whole, and
    // at 16 bytes a pixel that cost more than the conversions it saves.
    const composite::ColorFormat planes = window.planes();
    composite::Image current =
        window.capture(in_window, touched, depth, planes,
                       scratch.take(window.capture_shape(in_window, touched, depth, planes)));
    // Tiles and depth frames take the format they are composited into;
    // a frame of other planes (a window's own `planes_color`) is converted.
    std::vector<composite::Image> converted;
    converted.reserve(frames.size());
    auto in_format = [&](std::size_t i) -> const composite::Image& {
        if (frames[i]->color_format == current.color_format || !frames[i]->has_color()) {
            return *frames[i];
        }
        converted.push_back(composite::convert_color(*frames[i], current.color_format));
        return converted.back();
    };
    int lowest = task.input_frames.front().order;
    for (const auto& in : task.input_frames) lowest = std::min(lowest, in.order);
    // The channel's own pixels win ties and lie at the back: they were
    // there first, as in a framebuffer that frames are drawn into.
    const int own_order = lowest - 1;
    // In a blend they take the order the plan left free for the slab they
    // hold: the lowest no input has. Pixels this channel did not draw are
    // transparent, which blend the same in any order.
    std::set<int> orders;
    for (const auto& in : task.input_frames) orders.insert(in.order);
    int own_alpha_order = 0;
    while (orders.count(own_alpha_order)) ++own_alpha_order;

    // Tiles and depth frames in the order given, a run of depth frames over
    // one region in one pass; translucent frames after, all at once, back to
    // front.
    std::vector<composite::CompositeInput> depth_run;
    std::vector<composite::SparseInput> sparse_run;
    core::PixelViewport depth_region;
    auto composite_run = [&] {
        if (depth_run.empty() && sparse_run.empty()) return;
        if (depth_run.empty()) {
            // Over the window's pixels where they lie, reading the active
            // pixels alone.
            composite::composite_depth(sparse_run, current, depth_region);
            sparse_run.clear();
            return;
        }
        std::vector<composite::Image> expanded;
        expanded.reserve(sparse_run.size());
        for (const auto& in : sparse_run) {
            expanded.push_back(composite::to_dense(*in.image));
            depth_run.push_back({&expanded.back(), in.order});
        }
        sparse_run.clear();
        composite::Image base;
        if (depth_region == current.viewport) {
            // The composite writes every pixel of its region: when that is
            // all of `current`, the captured pixels are the base as they
            // are and the result goes into reused buffers, with no copy.
            base = std::move(current);
            current = take_like(base);
        } else {
            base = current;
        }
        depth_run.push_back({&base, own_order});
        composite::composite_depth(depth_run, current, depth_region);
        depth_run.clear();
        scratch.give(std::move(base));
    };
    std::vector<composite::CompositeInput> translucent;
    auto region_of_alpha = current.viewport;
    for (std::size_t i = 0; i < task.input_frames.size(); ++i) {
        if (straight[i]) continue;
        const auto& in = task.input_frames[i];
        const auto region = composite::intersect(viewports[i], current.viewport);
        if (region.empty()) continue;
        const bool in_run = !depth_run.empty() || !sparse_run.empty();
        if (in.op != CompositeOp::depth || (in_run && region != depth_region)) composite_run();
        switch (in.op) {
            case CompositeOp::tile:
                if (frames[i]->has_depth() == current.has_depth() &&
                    frames[i]->color_format == current.color_format) {
                    composite::assemble_tile(*frames[i], current);
                } else {
                    composite::place_color(*frames[i], current);
                }
                break;
            case CompositeOp::depth:
                depth_region = region;
                if (sparse[i] && sparse[i]->color_format != current.color_format) {
                    converted.push_back(composite::convert_color(composite::to_dense(*sparse[i]),
                                                                 current.color_format));
                    depth_run.push_back({&converted.back(), in.order});
                } else if (sparse[i]) {
                    sparse_run.push_back({sparse[i].get(), in.order});
                } else {
                    depth_run.push_back({&in_format(i), in.order});
                }
                break;
            case CompositeOp::alpha:
                translucent.push_back({frames[i].get(), in.order});
                region_of_alpha = composite::intersect(region_of_alpha, viewports[i]);
                break;
        }
    }
    composite_run();
    if (!translucent.empty()) {
        // The blend writes over `current` what it reads as the channel's
        // own slab. Where it writes all of `current`, the captured pixels
        // are that slab as they are and the blend goes into reused buffers;
        // otherwise the slab is a copy, so the pixels outside keep theirs.
        composite::Image base;
        if (region_of_alpha == current.viewport) {
            base = std::move(current);
            current = take_like(base);
        } else {
            base = take_like(current);
            std::copy(current.color.cbegin(), current.color.cend(), base.color.begin());
            std::copy(current.depth.cbegin(), current.depth.cend(), base.depth.begin());
        }
        translucent.push_back({&base, own_alpha_order});
        composite::composite_alpha(translucent, current, region_of_alpha,
                                   composite::Accumulation::float32);
        scratch.give(std::move(base));
    }
    window.replace(in_window, scratch.share(std::move(current)));
    place_straight();
}

void Pipeline::Impl::run_pipe(const core::FramePlan& plan,
                              const std::vector<const ChannelPlan*>& channels,
                              FrameExchange& exchange, const OutputSink& sink,
                              const OutputMemory& memory, std::vector<TaskStatistics>& stats,
                              std::vector<DestinationImage>& shown) {
    using Clock = std::chrono::steady_clock;
    std::vector<std::size_t> next(channels.size(), 0);
    // When each channel's next task began to wait for its input frames.
    std::vector<std::optional<Clock::time_point>> waiting(channels.size());
    // The destinations each channel shows: several where views' segments
    // share its window, each its own part of it.
    std::vector<std::vector<int>> destinations(channels.size());
    for (std::size_t c = 0; c < channels.size(); ++c) {
        for (std::size_t d = 0; d < plan.destinations.size(); ++d) {
            if (plan.destinations[d].channel == channels[c]->channel) {
                destinations[c].push_back(int(d));
            }
        }
    }
    EyePairs pairs;
    // A window shows on screen what fills it.
    const auto show_all = [&](std::size_t c, core::Eye eye) {
        for (const int d : destinations[c]) {
            const core::Destination& destination = plan.destinations[std::size_t(d)];
            std::optional<DestinationImage> image = show(plan, d, *channels[c], eye, memory);
            if (destination.anaglyph) image = pairs.add(std::move(*image), *destination.anaglyph);
            if (!image) continue;
            Window& window = window_of(*channels[c]);
            if (window.backend() == Backend::glfw &&
                image->image.viewport.w == channels[c]->window_size.w &&
                image->image.viewport.h == channels[c]->window_size.h) {
                window.show(image->image);
            }
            shown.push_back(std::move(*image));
        }
    };
    // What a readback reads into: memory lent for sending, else buffers
    // of earlier frames; nothing for other tasks.
    auto read_into = [&](const ChannelPlan& channel, std::size_t task) -> composite::Image {
        const PlanTask& t = channel.tasks[task];
        if (t.kind != TaskKind::readback) return {};
        return read_buffers(memory, channel, task, window_of(channel).shape_of(t));
    };
    for (const ChannelPlan* channel : channels) {
        window_of(*channel).set_quality(plan.interactive ? std::optional(interactive)
                                                         : std::nullopt);
    }
    auto done = [&] {
        for (std::size_t c = 0; c < channels.size(); ++c) {
            if (next[c] < channels[c]->tasks.size()) return false;
        }
        return true;
    };
    while (!done()) {
        const std::size_t seen = exchange.size();
        bool progress = false;
        for (std::size_t c = 0; c < channels.size(); ++c) {
            const ChannelPlan& channel = *channels[c];
            Window& window = window_of(channel);
            while (next[c] < channel.tasks.size()) {
                const PlanTask& task = channel.tasks[next[c]];
                if (task.kind == TaskKind::assemble &&
                    !exchange.has_all(task.input_frames, task.eye)) {
                    if (!waiting[c]) waiting[c] = Clock::now();
                    break;
                }
                if (next[c] > 0 && channel.tasks[next[c] - 1].eye != task.eye) {
                    show_all(c, channel.tasks[next[c] - 1].eye);
                }
                TaskStatistics s;
                s.channel = channel.channel;
                try {
                    if (task.kind == TaskKind::assemble) {
                        const auto start = Clock::now();
                        if (waiting[c]) {
                            s.wait_seconds =
                                std::chrono::duration<double>(start - *waiting[c]).count();
                            waiting[c].reset();
                        }
                        assemble(window, task, exchange);
                        s.kind = task.kind;
                        s.eye = task.eye;
                        s.range = task.range;
                        s.compound = task.compound;
                        s.pixel_viewport = task.pixel_viewport;
                        s.seconds = std::chrono::duration<double>(Clock::now() - start).count();
                    } else if (auto image = window.execute(task, s, read_into(channel, next[c]))) {
                        // Back to the pool once the exchange and the sends
                        // that lend its pixels are done with it.
                        auto shared = scratch.share(std::move(*image));
                        if (sink) sink(channel, next[c], shared, s);
                        exchange.put(channel.channel, task.output_frame, task.eye,
                                     std::move(shared));
                    }
                } catch (const std::exception& e) {
                    throw std::runtime_error(place(channel, next[c]) + ": " + e.what());
                }
                stats.push_back(std::move(s));
                ++next[c];
                progress = true;
                if (next[c] == channel.tasks.size()) show_all(c, task.eye);
            }
        }
        if (progress || done()) continue;
        if (exchange.failed()) throw GaveUp(exchange.failure());
        if (!exchange.wait(seen, input_timeout)) {
            for (std::size_t c = 0; c < channels.size(); ++c) {
                if (next[c] < channels[c]->tasks.size()) {
                    std::string missing;
                    for (const auto& in : channels[c]->tasks[next[c]].input_frames) {
                        missing += " \"" + in.name + "\" from " + in.from_channel;
                    }
                    throw std::runtime_error(place(*channels[c], next[c]) +
                                             ": input frames never arrived:" + missing);
                }
            }
        }
    }
    pairs.check_done(plan);
}

Pipeline::Pipeline(std::shared_ptr<const SceneData> scene, Backend backend, bool destination_depth,
                   InteractiveQuality interactive)
    : impl_(std::make_unique<Impl>()) {
    if (!scene) throw std::invalid_argument("pipeline: no scene");
    impl_->scene = std::move(scene);
    impl_->backend = backend;
    impl_->destination_depth = destination_depth;
    impl_->interactive = interactive;
}

Pipeline::~Pipeline() {
    // Each window goes on the thread that made its context.
    std::vector<std::future<void>> gone;
    for (auto& [key, pipe] : impl_->pipes) {
        gone.push_back(pipe->post([this, prefix = key + "/"] {
            for (auto it = impl_->windows.begin(); it != impl_->windows.end();) {
                if (it->first.rfind(prefix, 0) == 0) {
                    it->second.reset();
                }
                ++it;
            }
        }));
    }
    for (auto& g : gone) g.wait();
}

FrameResult Pipeline::run(const core::FramePlan& plan) {
    FrameExchange exchange;
    FrameResult result = run(plan, exchange, {});
    for (std::size_t d = 0; d < plan.destinations.size(); ++d) {
        const bool found =
            std::any_of(result.destinations.begin(), result.destinations.end(),
                        [&](const DestinationImage& i) { return i.destination == int(d); });
        if (!found) {
            throw std::runtime_error("frame " + std::to_string(plan.frame) + ": destination " +
                                     plan.destinations[d].channel + " has no tasks in the plan");
        }
    }
    return result;
}

std::shared_ptr<const composite::Image> Pipeline::share(composite::Image image) {
    return impl_->scratch.share(std::move(image));
}

FrameResult Pipeline::run(const core::FramePlan& plan, FrameExchange& exchange,
                          const OutputSink& sink, const OutputMemory& memory) {
    std::map<std::string, std::vector<const ChannelPlan*>> by_pipe;
    for (const ChannelPlan& c : plan.channels) by_pipe[Impl::pipe_key(c)].push_back(&c);
    // Window objects are created on the pipe threads; the map entries for
    // them are made here, so no thread changes the map's shape.
    for (const ChannelPlan& c : plan.channels) impl_->windows[Impl::window_key(c)];
    for (const auto& [key, channels] : by_pipe) {
        auto& pipe = impl_->pipes[key];
        if (!pipe) pipe = std::make_unique<PipeThread>();
    }

    std::map<std::string, std::vector<TaskStatistics>> stats;
    std::map<std::string, std::vector<DestinationImage>> shown;
    for (const auto& [key, channels] : by_pipe) {
        stats[key];
        shown[key];
    }
    std::vector<std::pair<std::string, std::future<void>>> running;
    for (const auto& [key, channels] : by_pipe) {
        running.emplace_back(key, impl_->pipes[key]->post([&, key = key, channels = channels] {
            try {
                impl_->run_pipe(plan, channels, exchange, sink, memory, stats[key], shown[key]);
            } catch (const GaveUp&) {
                throw;
            } catch (const std::exception&) {
                exchange.fail("pipe " + key + " failed");
                throw;
            }
        }));
    }
    std::string failures;
    std::string gave_up;  // why pipes stopped when none of this run failed itself
    for (auto& [key, done] : running) {
        try {
            done.get();
        } catch (const GaveUp& e) {
            gave_up = e.what();
        } catch (const std::exception& e) {
            failures +=
                (failures.empty() ? "" : "; ") + std::string("pipe ") + key + ": " + e.what();
        }
    }
    if (failures.empty()) failures = gave_up;
    if (!failures.empty()) {
        throw std::runtime_error("frame " + std::to_string(plan.frame) + ": " + failures);
    }

    FrameResult result;
    for (auto& [key, s] : stats) {
        for (auto& t : s) result.statistics.push_back(std::move(t));
    }
    for (auto& [key, images] : shown) {
        for (auto& image : images) result.destinations.push_back(std::move(image));
    }
    std::stable_sort(result.destinations.begin(), result.destinations.end(),
                     [](const DestinationImage& a, const DestinationImage& b) {
                         return a.destination < b.destination;
                     });
    return result;
}

}  // namespace tessera::render
