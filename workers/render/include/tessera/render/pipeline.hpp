// The paper's stand-alone mode: a whole FramePlan executed in one process.
// Every pipe of the plan gets one thread, which owns the pipe's windows
// (one context each) and runs its channels' tasks in plan order; output
// frames pass to input frames in memory, and assemble tasks composite them
// with tessera_composite. Windows live as long as the pipeline, so a frame
// that repeats the last one's draw is not drawn again.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "tessera/composite/image.hpp"
#include "tessera/core/frame_plan.hpp"
#include "tessera/render/context.hpp"
#include "tessera/render/frame_exchange.hpp"
#include "tessera/render/image_pool.hpp"
#include "tessera/render/interactive_quality.hpp"
#include "tessera/render/scene_data.hpp"
#include "tessera/render/task_statistics.hpp"

namespace tessera::render {

// A destination channel's pixels once an eye's tasks are done, over the
// scene's background, RGBA8 (rows bottom-up), with depth when the channel's
// tasks read or composited depth and the pipeline keeps destination depth.
struct DestinationImage {
    int destination = 0;  // index into FramePlan::destinations
    core::Eye eye = core::Eye::cyclop;
    composite::Image image;
    double seconds = 0;  // taking it from the window and finishing it
    bool ambient_occlusion = false;  // darkened by its occlusion, once composited
    bool fxaa = false;               // filtered by FXAA, once composited (Window::finish)
};

struct FrameResult {
    // Per destination, one image per eye it shows, in plan order (a stereo
    // destination: left, then right; an anaglyph one: one image of both
    // eyes, eye cyclop).
    std::vector<DestinationImage> destinations;
    // Every clear, draw, readback and assemble task, pipe by pipe in order.
    std::vector<TaskStatistics> statistics;
};

// Called on a pipe's thread with every output frame a readback produced
// (the producer's channel, the readback's index among its tasks, the image
// and the task's statistics), before the frame goes into the exchange: a
// render client sends it from here to the consumers in other processes.
// The image is shared, not copied: a sink may keep a reference (a payload
// sent from the image's own memory) past the frame.
using OutputSink = std::function<void(const core::ChannelPlan& producer, std::size_t task,
                                      const std::shared_ptr<const composite::Image>& image,
                                      TaskStatistics& stats)>;

// Called on a pipe's thread before a readback whose output frame the sink
// will see (`task` its index among the channel's tasks), and before a
// destination's image is taken from its window (no `task`): memory to read
// it into, an image of `shape` whose buffers are lent for writing (shared
// memory that the image is then sent from without copying the pixels
// again), or nothing for the pipeline's own buffers.
using OutputMemory = std::function<std::optional<composite::Image>(
    const core::ChannelPlan& channel, std::optional<std::size_t> task, const ImageShape& shape)>;

class Pipeline {
public:
    // `destination_depth`: destination images carry the depth their
    // channel composited with (a file of it is asked for); without it they
    // are color only, which is all a viewer is sent. `interactive`: what
    // the plans marked interactive are drawn at.
    Pipeline(std::shared_ptr<const SceneData> scene, Backend backend, bool destination_depth = true,
             InteractiveQuality interactive = {});
    ~Pipeline();
    Pipeline(const Pipeline&) = delete;
    Pipeline& operator=(const Pipeline&) = delete;

    // Runs one whole frame. Throws std::runtime_error naming the channel
    // and task that failed (an input frame nobody produced, a GL failure, a
    // destination without tasks); the pipeline stays usable for the next
    // frame.
    FrameResult run(const core::FramePlan& plan);

    // Runs the channels `plan` has, which may be part of a frame: input
    // frames from channels elsewhere arrive in `exchange` from another
    // thread, `sink` sees every output frame, and `memory`, where given,
    // may lend what they are read into. The result holds the destinations
    // whose channels the plan has. A failed exchange stops the frame with
    // its reason.
    FrameResult run(const core::FramePlan& plan, FrameExchange& exchange, const OutputSink& sink,
                    const OutputMemory& memory = {});

    // A destination's image for readers on any thread, whose buffers come
    // back to the pipeline for later frames' reads once the last reference
    // goes: a frame's images need not be allocated anew every frame.
    std::shared_ptr<const composite::Image> share(composite::Image image);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::render
