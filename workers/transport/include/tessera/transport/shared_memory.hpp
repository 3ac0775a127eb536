// Frame parts between processes of one host and user through shared
// memory instead of a socket. Over an ipc:// socket the kernel copies every
// byte twice (into the socket's buffers and out again) and the receiver
// copies it a third time into its image; here the sender copies a plane
// once into a segment and the receiver decodes it from there in place.
//
// A segment is a file of the sender's private folder in /dev/shm (0700, as
// LocalFolder's): a header, then one plane's bytes. The header counts the
// receivers that still read the segment; the sender fills a segment only
// when that count is zero, and each receiver lowers it once it has done
// with the bytes, so no message goes back to the sender.
//
// Who may use a segment: processes of the folder owner's user (the
// kernel's rule for the folder). A receiver opens only regular files of its
// own user in such a folder, of the size the message states, filled the
// time the message names; anything else is refused.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tessera/transport/frame_transfer.hpp"

namespace tessera::transport {

// Where segments live unless told otherwise: a memory file system.
inline constexpr std::string_view shared_memory_root = "/dev/shm";

struct SharedMemoryLimits {
    // Planes smaller than this go through the socket: they cost little to
    // copy there, and every plane in flight holds a segment of its own.
    std::size_t min_plane_bytes = 16 * 1024;
    // All of a pool's segments together; past it, planes go through the
    // socket until receivers give segments back.
    std::size_t max_pool_bytes = std::size_t{512} << 20;
    // A segment still held this long after it was claimed is taken to be
    // held by a receiver that is gone (a frame gives up on its inputs after
    // two minutes): when the pool needs room it forgets the segment and
    // removes its file. A receiver still reading keeps its mapping; only
    // the name goes, and the pages with the last mapping.
    std::chrono::milliseconds max_hold = std::chrono::minutes(2);
};

class SharedMemoryPool {
public:
    // Makes the pool's folder, tessera-shm-PREFIX-XXXXXX under `root`.
    // Throws std::runtime_error naming the folder when it cannot be made,
    // std::invalid_argument for a prefix of other than letters, digits, '-'.
    SharedMemoryPool(std::string_view prefix, SharedMemoryLimits limits = {},
                     std::string_view root = shared_memory_root);
    // Removes the folder; receivers keep the segments they have mapped.
    ~SharedMemoryPool();
    SharedMemoryPool(const SharedMemoryPool&) = delete;
    SharedMemoryPool& operator=(const SharedMemoryPool&) = delete;

    // `message` with each plane of at least min_plane_bytes copied into a
    // segment that `readers` receivers give back; a plane the pool has no
    // room for stays in its payload part. Not thread-safe: one owner.
    FrameMessage place(const FrameMessage& message, std::uint32_t readers);

    struct Segment;
    // place() in two steps, so that the owner's lock need not be held
    // while the bytes are copied: claim() picks the segments (one owner, as
    // above), fill() copies the planes into them and publishes them to
    // `readers` receivers, on any thread, while the pool lives. Every
    // placement is filled, once, or its segments stay claimed; fill()
    // throws std::invalid_argument for no readers, giving them up.
    struct PlacedPlane {
        std::size_t part = 0;  // in the message's payloads
        Segment* segment = nullptr;
        bool in_place = false;  // the plane was written into the segment lent
    };
    struct Placement {
        FrameMessage message;  // the header names the segments
        std::vector<PlacedPlane> planes;
    };
    Placement claim(const FrameMessage& message);
    static FrameMessage fill(const FrameMessage& message, Placement placement,
                             std::uint32_t readers);
    // Gives back one receiver's hold on each segment `message` names, for a
    // receiver the message never reached.
    void release(const FrameMessage& message);

    // A segment's bytes lent to the owner to write a plane into before the
    // message that carries the plane is placed: claim() of a plane that
    // lies within a lent segment's bytes publishes that segment, naming the
    // plane's offset in it, and copies nothing. The segment is not lent or
    // claimed again while `hold`, or a copy of it, lives, and stays mapped
    // as long; its receivers hold it as for any other plane.
    struct Loan {
        std::uint8_t* data = nullptr;
        std::size_t size = 0;
        std::shared_ptr<const void> hold;
    };
    // At least `size` bytes, or nothing where a plane of this size would
    // go through the socket (under min_plane_bytes, no room). One owner,
    // as claim().
    std::optional<Loan> lend(std::size_t size);

    const std::string& folder() const { return folder_; }
    std::size_t segments() const { return segments_.size(); }
    std::size_t bytes() const { return bytes_; }

private:
    Segment* find_free(std::size_t size);
    Segment* lent_at(const void* data, std::size_t size);
    Segment* make_segment(std::size_t size);
    void warn_full(std::size_t capacity, const std::string& why);

    const SharedMemoryLimits limits_;
    std::string folder_;
    int owner_fd_ = -1;  // its lock tells other processes this pool is alive
    std::uint64_t made_ = 0;
    // Shared with the holds of loans, which keep a segment mapped.
    std::vector<std::shared_ptr<Segment>> segments_;
    std::size_t bytes_ = 0;
    bool warned_full_ = false;
};

// The receiving side: maps the segments messages name, keeping the
// mappings for the next frames. Used from one thread.
class SharedMemoryReader {
public:
    // At most `max_segments` mappings are kept; a message that needs more
    // while all are in use is refused.
    explicit SharedMemoryReader(std::size_t max_segments = 256);
    ~SharedMemoryReader();
    SharedMemoryReader(const SharedMemoryReader&) = delete;
    SharedMemoryReader& operator=(const SharedMemoryReader&) = delete;

    // Replaces the payload of each plane of `message` that names a segment
    // by the segment's bytes, read in place, and clears the name; the
    // segment goes back to its sender when that part is destroyed. Throws
    // TransportError naming the plane for a segment that is not a sender's
    // of this user, is smaller than the plane, or holds another filling;
    // the planes resolved before it are given back, the ones after it are
    // not looked at (their sender's pool is bounded).
    void resolve(FrameMessage& message);

    std::size_t mapped() const { return mappings_.size(); }

    struct Mapping;

private:
    std::shared_ptr<Mapping> map(const std::string& path, const char* plane);

    const std::size_t max_segments_;
    std::map<std::string, std::shared_ptr<Mapping>> mappings_;
};

// Whether a plane of `message` names a segment: a message that came over
// TCP must not.
bool names_shared_memory(const FrameMessage& message);

}  // namespace tessera::transport
