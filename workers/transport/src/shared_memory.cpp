#include "tessera/transport/shared_memory.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <new>
#include <stdexcept>
#include <utility>

#include "tessera/transport/local_link.hpp"
#include "tessera/transport/transport_error.hpp"

namespace tessera::transport {

namespace {

namespace fs = std::filesystem;

constexpr std::string_view folder_prefix = "tessera-shm-";
constexpr std::string_view segment_prefix = "segment-";
// The file whose lock says the pool's owner is alive.
constexpr std::string_view owner_file = "owner";
constexpr std::uint64_t segment_magic = 0x31'6d'68'73'61'72'65'74;  // "terashm1" in memory
// Segment sizes: powers of two from 64 KiB to 1 MiB, then steps of 1 MiB,
// so that frames whose region of interest differs by a few rows reuse one
// segment and a pool holds few sizes.
constexpr std::size_t smallest_segment = std::size_t{64} << 10;
constexpr std::size_t segment_step = std::size_t{1} << 20;

std::size_t segment_capacity(std::size_t size) {
    if (size >= segment_step) return (size + segment_step - 1) / segment_step * segment_step;
    std::size_t capacity = smallest_segment;
    while (capacity < size) capacity *= 2;
    return capacity;
}
// No plane is larger (ReceiveLimits' bound on a payload, and more).
constexpr std::size_t max_segment_bytes = std::size_t{1} << 30;

// The start of every segment; the plane's bytes follow at header_bytes.
// Sender and receivers are different processes: the counters must be
// atomic in memory itself, not through a lock of one process.
struct SegmentHeader {
    std::uint64_t magic = segment_magic;
    std::atomic<std::uint64_t> generation{0};
    std::atomic<std::uint32_t> readers{0};
};
static_assert(std::atomic<std::uint64_t>::is_always_lock_free &&
                  std::atomic<std::uint32_t>::is_always_lock_free,
              "segment counters are shared between processes");
constexpr std::size_t header_bytes = 64;
static_assert(sizeof(SegmentHeader) <= header_bytes);

std::string error_text() { return std::strerror(errno); }

// The planes of `header` in the order of their payload parts.
std::vector<v1::PlaneTransfer*> planes_of(v1::FramePart& header) {
    std::vector<v1::PlaneTransfer*> planes;
    if (header.has_runs_plane()) planes.push_back(header.mutable_runs_plane());
    if (header.has_color_plane()) planes.push_back(header.mutable_color_plane());
    if (header.has_depth_plane()) planes.push_back(header.mutable_depth_plane());
    return planes;
}

// Whether nobody holds the owner lock of the pool folder `path`: its
// process has gone, and the kernel dropped the lock with it.
bool abandoned(const fs::path& path) {
    const int fd = ::open((path / owner_file).c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) return errno == ENOENT;
    const bool free = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
    ::close(fd);
    return free;
}

}  // namespace

struct SharedMemoryPool::Segment {
    std::string path;
    std::size_t capacity = 0;  // bytes after the header
    void* base = nullptr;
    // Claimed for a plane whose bytes are not in yet: set by the pool's
    // owner, cleared by whichever thread fills it, after the readers count.
    std::atomic<bool> claimed{false};
    std::chrono::steady_clock::time_point claimed_at;  // by the owner, at claim()
    // Holds of loans of this segment alive, released on any thread.
    std::atomic<std::uint32_t> lent{0};
    bool free() const {
        return !claimed.load(std::memory_order_acquire) &&
               lent.load(std::memory_order_acquire) == 0 &&
               header()->readers.load(std::memory_order_acquire) == 0;
    }
    SegmentHeader* header() const { return static_cast<SegmentHeader*>(base); }
    std::uint8_t* data() const { return static_cast<std::uint8_t*>(base) + header_bytes; }
    ~Segment() {
        if (base) ::munmap(base, header_bytes + capacity);
    }
};

SharedMemoryPool::SharedMemoryPool(std::string_view prefix, SharedMemoryLimits limits,
                                   std::string_view root)
    : limits_(limits) {
    check_folder_prefix(prefix, "shared memory");
    // A pool killed before its destructor ran would hold its segments'
    // memory until the next boot.
    remove_abandoned_folders(std::string(root), folder_prefix, abandoned);
    folder_ = make_private_folder(
        std::string(root) + "/" + std::string(folder_prefix) + std::string(prefix),
        "shared memory");
    // Held until this process ends, however it ends.
    const std::string owner = folder_ + "/" + std::string(owner_file);
    owner_fd_ = ::open(owner.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (owner_fd_ < 0 || ::flock(owner_fd_, LOCK_EX | LOCK_NB) != 0) {
        const std::string why = error_text();
        if (owner_fd_ >= 0) ::close(owner_fd_);
        std::error_code ignored;
        fs::remove_all(folder_, ignored);
        throw std::runtime_error("shared memory: cannot lock " + owner + ": " + why);
    }
}

SharedMemoryPool::~SharedMemoryPool() {
    segments_.clear();
    std::error_code error;
    fs::remove_all(folder_, error);
    if (error) spdlog::warn("shared memory {}: cannot remove it: {}", folder_, error.message());
    ::close(owner_fd_);
}

SharedMemoryPool::Segment* SharedMemoryPool::find_free(std::size_t size) {
    Segment* best = nullptr;
    for (const auto& s : segments_) {
        if (s->capacity >= size && s->free() && (!best || s->capacity < best->capacity)) {
            best = s.get();
        }
    }
    return best;
}

SharedMemoryPool::Segment* SharedMemoryPool::make_segment(std::size_t size) {
    const std::size_t capacity = segment_capacity(size);
    // Room is made by dropping free segments too small for this plane, and
    // segments held past max_hold.
    const auto now = std::chrono::steady_clock::now();
    auto abandoned = [&](const Segment& s) {
        return !s.claimed.load(std::memory_order_acquire) &&
               s.lent.load(std::memory_order_acquire) == 0 && now - s.claimed_at > limits_.max_hold;
    };
    for (auto it = segments_.begin();
         bytes_ + capacity > limits_.max_pool_bytes && it != segments_.end();) {
        if ((*it)->free() || abandoned(**it)) {
            ::unlink((*it)->path.c_str());
            bytes_ -= (*it)->capacity;
            it = segments_.erase(it);
        } else {
            ++it;
        }
    }
    if (bytes_ + capacity > limits_.max_pool_bytes || capacity > max_segment_bytes) {
        warn_full(capacity,
                  "the pool's " + std::to_string(limits_.max_pool_bytes) + " bytes are in use");
        return nullptr;
    }

    auto segment = std::make_shared<Segment>();
    segment->path = folder_ + "/" + std::string(segment_prefix) + std::to_string(++made_);
    const int fd =
        ::open(segment->path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd < 0) {
        spdlog::warn("shared memory: cannot make {}: {}", segment->path, error_text());
        return nullptr;
    }
    // The pages are taken now: a full memory file system refuses here, not
    // with SIGBUS at the first write to an unbacked page.
    const int allocated = ::posix_fallocate(fd, 0, off_t(header_bytes + capacity));
    void* base = allocated == 0 ? ::mmap(nullptr, header_bytes + capacity, PROT_READ | PROT_WRITE,
                                         MAP_SHARED, fd, 0)
                                : MAP_FAILED;
    const std::string why = allocated != 0 ? std::strerror(allocated) : error_text();
    ::close(fd);
    if (base == MAP_FAILED) {
        ::unlink(segment->path.c_str());
        warn_full(capacity, why);
        return nullptr;
    }
    segment->base = base;
    segment->capacity = capacity;
    new (base) SegmentHeader{};
    bytes_ += capacity;
    segments_.push_back(std::move(segment));
    return segments_.back().get();
}

void SharedMemoryPool::warn_full(std::size_t capacity, const std::string& why) {
    // Once per pool: a full memory file system stays full for many frames.
    if (warned_full_) return;
    warned_full_ = true;
    spdlog::warn(
        "shared memory {}: no segment of {} bytes: {}; planes that find no room go "
        "through the socket (said once)",
        folder_, capacity, why);
}

SharedMemoryPool::Placement SharedMemoryPool::claim(const FrameMessage& message) {
    Placement placement;
    placement.message.header = message.header;
    const auto planes = planes_of(placement.message.header);
    for (std::size_t i = 0; i < message.payloads.size(); ++i) {
        // message_t::copy only shares the buffer, it has no const overload.
        auto& payload = const_cast<zmq::message_t&>(message.payloads[i]);
        const std::size_t size = payload.size();
        Segment* segment = nullptr;
        bool in_place = false;
        if (planes.size() == message.payloads.size() && size >= limits_.min_plane_bytes) {
            segment = lent_at(payload.data(), size);
            in_place = segment != nullptr;
            if (!segment) segment = find_free(size);
            if (!segment) segment = make_segment(size);
        }
        if (!segment) {
            placement.message.payloads.emplace_back().copy(payload);
            continue;
        }
        segment->claimed.store(true, std::memory_order_relaxed);
        segment->claimed_at = std::chrono::steady_clock::now();
        SegmentHeader& header = *segment->header();
        const std::uint64_t generation = header.generation.load(std::memory_order_relaxed) + 1;
        header.generation.store(generation, std::memory_order_relaxed);
        auto& shared = *planes[i]->mutable_shared();
        shared.set_path(segment->path);
        shared.set_generation(generation);
        if (in_place) {
            shared.set_offset(
                std::uint64_t(static_cast<const std::uint8_t*>(payload.data()) - segment->data()));
        }
        placement.message.payloads.emplace_back();
        placement.planes.push_back({i, segment, in_place});
    }
    return placement;
}

FrameMessage SharedMemoryPool::fill(const FrameMessage& message, Placement placement,
                                    std::uint32_t readers) {
    if (readers == 0) {
        for (const auto& plane : placement.planes) {
            plane.segment->claimed.store(false, std::memory_order_release);
        }
        throw std::invalid_argument("shared memory: a plane for no receiver");
    }
    for (const auto& [part, segment, in_place] : placement.planes) {
        const auto& payload = message.payloads[part];
        if (!in_place) std::memcpy(segment->data(), payload.data(), payload.size());
        // Publishes the bytes and the generation to receivers, which load
        // the count with acquire before they read either; the segment is
        // free to claim again only once they all gave it back.
        segment->header()->readers.store(readers, std::memory_order_release);
        segment->claimed.store(false, std::memory_order_release);
    }
    return std::move(placement.message);
}

FrameMessage SharedMemoryPool::place(const FrameMessage& message, std::uint32_t readers) {
    if (readers == 0) throw std::invalid_argument("shared memory: a plane for no receiver");
    return fill(message, claim(message), readers);
}

std::optional<SharedMemoryPool::Loan> SharedMemoryPool::lend(std::size_t size) {
    if (size < limits_.min_plane_bytes) return std::nullopt;
    Segment* found = find_free(size);
    if (!found) found = make_segment(size);
    if (!found) return std::nullopt;
    std::shared_ptr<Segment> segment;
    for (const auto& s : segments_) {
        if (s.get() == found) segment = s;
    }
    segment->lent.fetch_add(1, std::memory_order_acq_rel);
    std::uint8_t* data = segment->data();
    std::shared_ptr<const void> hold(
        data, [segment](const void*) { segment->lent.fetch_sub(1, std::memory_order_acq_rel); });
    return Loan{data, size, std::move(hold)};
}

SharedMemoryPool::Segment* SharedMemoryPool::lent_at(const void* data, std::size_t size) {
    const auto* at = static_cast<const std::uint8_t*>(data);
    for (const auto& s : segments_) {
        // Lent, not yet published: a second placement of the same bytes
        // copies them, as the segment's receivers may still read.
        if (at >= s->data() && at <= s->data() + s->capacity &&
            size <= std::size_t(s->data() + s->capacity - at) &&
            s->lent.load(std::memory_order_acquire) > 0 &&
            !s->claimed.load(std::memory_order_acquire) &&
            s->header()->readers.load(std::memory_order_acquire) == 0) {
            return s.get();
        }
    }
    return nullptr;
}

void SharedMemoryPool::release(const FrameMessage& message) {
    auto header = message.header;
    for (const auto* plane : planes_of(header)) {
        if (!plane->has_shared()) continue;
        for (const auto& s : segments_) {
            if (s->path != plane->shared().path()) continue;
            auto& readers = s->header()->readers;
            std::uint32_t now = readers.load(std::memory_order_acquire);
            while (now > 0 && !readers.compare_exchange_weak(now, now - 1)) {
            }
        }
    }
}

struct SharedMemoryReader::Mapping {
    int fd = -1;  // kept to see, by its link count, a segment its sender has dropped
    void* base = nullptr;
    std::size_t size = 0;
    SegmentHeader* header() const { return static_cast<SegmentHeader*>(base); }
    ~Mapping() {
        if (base) ::munmap(base, size);
        if (fd >= 0) ::close(fd);
    }
};

namespace {

// What a resolved payload part holds on to: the mapping stays while the
// part is alive, and the segment goes back to its sender with the part.
struct Hold {
    std::shared_ptr<SharedMemoryReader::Mapping> mapping;
};

}  // namespace

SharedMemoryReader::SharedMemoryReader(std::size_t max_segments) : max_segments_(max_segments) {}

SharedMemoryReader::~SharedMemoryReader() = default;

std::shared_ptr<SharedMemoryReader::Mapping> SharedMemoryReader::map(const std::string& path,
                                                                     const char* plane) {
    if (const auto found = mappings_.find(path); found != mappings_.end()) return found->second;
    auto refuse = [&](const std::string& why) -> std::shared_ptr<Mapping> {
        throw TransportError(std::string(plane) + " plane in shared memory " + path + ": " + why);
    };
    const fs::path file(path);
    if (!file.is_absolute() || file.lexically_normal() != file ||
        !file.filename().string().starts_with(segment_prefix) ||
        !file.parent_path().filename().string().starts_with(folder_prefix)) {
        return refuse("not a segment file of a tessera-shm- folder");
    }
    struct stat folder {};
    if (::lstat(file.parent_path().c_str(), &folder) != 0 || !S_ISDIR(folder.st_mode) ||
        folder.st_uid != ::geteuid() || (folder.st_mode & 077) != 0) {
        return refuse("its folder is not a private folder of this user");
    }
    if (mappings_.size() >= max_segments_) {
        // Segments no part holds now and whose sender has dropped them
        // first, then any no part holds.
        for (const bool only_dropped : {true, false}) {
            for (auto it = mappings_.begin(); it != mappings_.end();) {
                struct stat seen {};
                const bool dropped = ::fstat(it->second->fd, &seen) == 0 && seen.st_nlink == 0;
                if (it->second.use_count() == 1 && (dropped || !only_dropped)) {
                    it = mappings_.erase(it);
                } else {
                    ++it;
                }
            }
            if (mappings_.size() < max_segments_) break;
        }
        if (mappings_.size() >= max_segments_) {
            return refuse("all " + std::to_string(max_segments_) + " mappings are in use");
        }
    }
    auto mapping = std::make_shared<Mapping>();
    mapping->fd = ::open(path.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC);
    if (mapping->fd < 0) return refuse("cannot open it: " + error_text());
    struct stat seen {};
    if (::fstat(mapping->fd, &seen) != 0 || !S_ISREG(seen.st_mode) || seen.st_uid != ::geteuid()) {
        return refuse("not a regular file of this user");
    }
    const auto size = static_cast<std::size_t>(seen.st_size);
    if (size < header_bytes || size > header_bytes + max_segment_bytes) {
        return refuse("of " + std::to_string(size) + " bytes, expected " +
                      std::to_string(header_bytes) + " to " +
                      std::to_string(header_bytes + max_segment_bytes));
    }
    void* base = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, mapping->fd, 0);
    if (base == MAP_FAILED) return refuse("cannot map it: " + error_text());
    mapping->base = base;
    mapping->size = size;
    if (mapping->header()->magic != segment_magic) return refuse("not a segment");
    mappings_.emplace(path, mapping);
    return mapping;
}

void SharedMemoryReader::resolve(FrameMessage& message) {
    const auto planes = planes_of(message.header);
    const bool any = std::any_of(planes.begin(), planes.end(),
                                 [](const v1::PlaneTransfer* p) { return p->has_shared(); });
    if (!any) return;
    if (planes.size() != message.payloads.size()) {
        throw TransportError("frame part of " + std::to_string(planes.size()) + " planes and " +
                             std::to_string(message.payloads.size()) +
                             " payloads names shared memory, expected one payload per plane");
    }
    // Resolved into a copy first: a refused plane leaves the message as it
    // came, and the parts made before it give their segments back.
    std::vector<zmq::message_t> resolved(planes.size());
    std::vector<const char*> names;
    if (message.header.has_runs_plane()) names.push_back("runs");
    if (message.header.has_color_plane()) names.push_back("color");
    names.push_back("depth");
    for (std::size_t i = 0; i < planes.size(); ++i) {
        const char* name = names[i];
        if (!planes[i]->has_shared()) {
            resolved[i].copy(message.payloads[i]);
            continue;
        }
        const auto& shared = planes[i]->shared();
        if (message.payloads[i].size() != 0) {
            throw TransportError(std::string(name) + " plane names shared memory and carries " +
                                 std::to_string(message.payloads[i].size()) +
                                 " bytes, expected none");
        }
        const auto mapping = map(shared.path(), name);
        const std::size_t size = planes[i]->encoded_size();
        const std::size_t capacity = mapping->size - header_bytes;
        if (shared.offset() > capacity || size > capacity - shared.offset()) {
            throw TransportError(std::string(name) + " plane of " + std::to_string(size) +
                                 " bytes in shared memory " + shared.path() + " of " +
                                 std::to_string(capacity) + ", from byte " +
                                 std::to_string(shared.offset()));
        }
        SegmentHeader& header = *mapping->header();
        if (header.readers.load(std::memory_order_acquire) == 0 ||
            header.generation.load(std::memory_order_relaxed) != shared.generation()) {
            throw TransportError(std::string(name) + " plane in shared memory " + shared.path() +
                                 ": filling " + std::to_string(shared.generation()) +
                                 " is not what it holds (filling " +
                                 std::to_string(header.generation.load()) + ", " +
                                 std::to_string(header.readers.load()) + " readers)");
        }
        auto hold = std::make_unique<Hold>(Hold{mapping});
        // The part only reads; ZeroMQ takes a mutable pointer all the same.
        resolved[i] = zmq::message_t(
            static_cast<std::uint8_t*>(mapping->base) + header_bytes + shared.offset(), size,
            [](void*, void* hint) {
                std::unique_ptr<Hold> held(static_cast<Hold*>(hint));
                held->mapping->header()->readers.fetch_sub(1, std::memory_order_release);
            },
            hold.get());
        hold.release();
    }
    message.payloads = std::move(resolved);
    for (auto* plane : planes) plane->clear_shared();
}

bool names_shared_memory(const FrameMessage& message) {
    const auto& header = message.header;
    return header.runs_plane().has_shared() || header.color_plane().has_shared() ||
           header.depth_plane().has_shared();
}

}  // namespace tessera::transport
