// A session's finished frames and everyone who waits for them. The control
// loop hands over each frame a session publishes (a pointer to the image,
// never the pixels) and says when a session is queued, starts and ends; it
// never waits here. Frame requests and the viewers' feeds wait here on
// their own threads, and the files they ask for are made on the broker's
// encoder threads, once per frame and format however many ask, and kept
// with the frame until a newer one replaces it.
//
// Owner: the broker, behind one mutex: the control loop and the HTTP
// threads only call it. The viewers' pace goes the other way, to the
// control loop, as Watch records it takes when watch_fd() is readable.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "tessera/server/caller.hpp"
#include "tessera/server/frame_encoder.hpp"
#include "tessera/server/frame_format.hpp"
#include "tessera/transport/frame_transfer.hpp"

namespace tessera::server {

struct FrameQuery {
    std::string session;
    int destination = 0;
    std::optional<std::uint64_t> after;  // set: a frame newer than this
    FrameFormat format;
};

struct FrameFile {
    std::string session;
    std::uint64_t frame = 0;
    std::uint32_t width = 0;  // the file's: a halved frame rounds up
    std::uint32_t height = 0;
    FrameFormat format;
    File file;
    bool interactive = false;  // drawn at the session's interactive quality
};

// What the viewers of one feed (a session's frames in one format) told:
// they took frame `taken` (none: none yet) and have room for a newer one;
// `viewers` 0: the last of them left. A continuous session renders no frame
// more than one past the newest frame its viewers took.
struct Watch {
    std::string session;
    int destination = 0;
    FrameFormat format;
    std::uint32_t viewers = 0;
    std::optional<std::uint64_t> taken;
};

class FrameBroker {
public:
    struct Options {
        // Threads that make files, and frames that may wait for one; beyond,
        // a request is refused as unavailable for a moment.
        int encoder_threads = 2;
        std::size_t max_encodings = 64;
    };

    explicit FrameBroker(Options options);
    // Ends every wait (unavailable), then stops the encoder.
    ~FrameBroker();
    FrameBroker(const FrameBroker&) = delete;
    FrameBroker& operator=(const FrameBroker&) = delete;

    // ---- the control loop's side ------------------------------------------
    // Accepted and waiting for pipes; its frames are `application`'s.
    void queued(const std::string& session, const std::string& application);
    // Placed and starting (queued before or not): from now on a wait
    // without a frame ends in "no frame within".
    void started(const std::string& session, const std::string& application);
    // The latest image of `destination`, drawn at the session's interactive
    // quality or not; an older frame than the one published is ignored.
    void publish(const std::string& session, int destination, std::uint64_t frame,
                 std::shared_ptr<const transport::FrameMessage> image, bool interactive = false);
    // No newer frame comes: whoever waits for one hears `why`, a sentence
    // ("session s1 failed: ..."); the frames published stay served.
    void ended(const std::string& session, const std::string& why);
    // Out of the listings: requests for it are not found from now on.
    void forget(const std::string& session);

    // ---- the viewers' pace -------------------------------------------------
    // A feed's viewers told; the newest word of each feed is kept.
    void watch(Watch watch);
    // The words told since the last call, for the control loop.
    std::vector<Watch> take_watches();
    // Readable (for zmq_poll) while words wait to be taken.
    int watch_fd() const { return watch_fd_; }

    // ---- the HTTP side -----------------------------------------------------
    // The file of the frame `query` asks for, waiting up to `timeout` for
    // one (0: answers at once) and then for its encoding, as `caller`.
    // Throws ApiError: not_found (no session the caller sees),
    // failed_precondition (it ended before a frame came), deadline_exceeded
    // (none in time), invalid_argument (the frame makes no such file),
    // unavailable (the encoder is full, or the server stops).
    FrameFile wait(const FrameQuery& query, const Caller& caller,
                   std::chrono::milliseconds timeout);

    // Ends every wait and each later one with unavailable.
    void shutdown();

private:
    // A published frame, and the files made of it so far (by format).
    struct Shown {
        std::uint64_t frame = 0;
        std::shared_ptr<const transport::FrameMessage> image;
        bool interactive = false;
        std::map<std::string, File> files;
        std::map<std::string, std::string> errors;  // formats it makes no file in
        std::set<std::string> encoding;             // formats on the encoder now
    };
    struct Entry {
        std::string application;
        bool started = false;
        std::optional<std::string> ended;  // why
        // Per destination; a waiter holds the frame it waits on, so a newer
        // one replaces it here without leaving the waiter without a file.
        std::map<int, std::shared_ptr<Shown>> latest;
    };

    static FrameFile answer(const Shown& shown, const FrameQuery& query, const File& file);

    const Options options_;
    int watch_fd_ = -1;
    mutable std::mutex mutex_;
    // A frame was published or encoded, a session ended, the broker stops.
    std::condition_variable changed_;
    std::map<std::string, Entry> sessions_;
    std::map<std::string, Watch> watches_;  // by session and format, the newest
    bool stopping_ = false;
    // Last: its threads stop first, while what their jobs touch still lives.
    FrameEncoder encoder_;
};

}  // namespace tessera::server
