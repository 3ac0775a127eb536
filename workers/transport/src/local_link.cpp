#include "tessera/transport/local_link.hpp"

#include <sodium.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <vector>

namespace tessera::transport {

namespace {

constexpr std::string_view ipc_scheme = "ipc://";
// The purpose BLAKE2b keys the local password with (16 to 64 bytes).
constexpr std::string_view password_purpose = "tessera local link password";
// As make_curve_server's: a client that does not finish its handshake in
// this time is dropped.
constexpr int handshake_ms = 10000;

std::string runtime_root() {
    const char* runtime = std::getenv("XDG_RUNTIME_DIR");
    if (runtime && *runtime) return runtime;
    return "/tmp";
}

// A folder younger than this may belong to a process that has not bound
// its sockets yet.
constexpr auto abandoned_after = std::chrono::minutes(1);

// True when nothing listens on the Unix socket at `path`: a connect is
// refused, as it is once the process that bound it has gone.
bool refuses_connections(const std::filesystem::path& path) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    const std::string name = path.string();
    if (name.size() >= sizeof(address.sun_path)) return false;
    std::memcpy(address.sun_path, name.c_str(), name.size() + 1);
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return false;
    const bool refused =
        ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0 &&
        errno == ECONNREFUSED;
    ::close(fd);
    return refused;
}

// Whether the folder `path` holds nothing but sockets nobody listens on.
bool holds_dead_sockets_only(const std::filesystem::path& path) {
    std::error_code error;
    for (auto it = std::filesystem::directory_iterator(path, error);
         !error && it != std::filesystem::directory_iterator(); it.increment(error)) {
        struct stat file {};
        if (::lstat(it->path().c_str(), &file) != 0 || !S_ISSOCK(file.st_mode) ||
            !refuses_connections(it->path())) {
            return false;
        }
    }
    return !error;
}

}  // namespace

void remove_abandoned_folders(const std::string& root, std::string_view prefix,
                              const std::function<bool(const std::filesystem::path&)>& abandoned) {
    namespace fs = std::filesystem;
    const auto now = fs::file_time_type::clock::now();
    // Every step takes an error code rather than throwing: a folder that
    // another process removes meanwhile is no reason to refuse a new one.
    std::error_code listing;
    for (auto it = fs::directory_iterator(root, listing);
         !listing && it != fs::directory_iterator(); it.increment(listing)) {
        const fs::path& path = it->path();
        struct stat folder {};
        if (!path.filename().string().starts_with(prefix) || ::lstat(path.c_str(), &folder) != 0 ||
            !S_ISDIR(folder.st_mode) || folder.st_uid != ::geteuid()) {
            continue;
        }
        std::error_code error;
        const auto modified = fs::last_write_time(path, error);
        if (error || now - modified < abandoned_after || !abandoned(path)) continue;
        fs::remove_all(path, error);
        if (error) {
            spdlog::warn("folder {}: left behind, but cannot remove it: {}", path.string(),
                         error.message());
        } else {
            spdlog::info("folder {}: removed, its owner had gone", path.string());
        }
    }
}

std::string host_identity() {
    std::ifstream boot("/proc/sys/kernel/random/boot_id");
    std::string boot_id;
    std::getline(boot, boot_id);
    struct stat mounts {};
    if (boot_id.empty() || ::stat("/proc/self/ns/mnt", &mounts) != 0) {
        // Without either, no two processes can be shown to share files:
        // every link goes over TCP.
        return {};
    }
    return boot_id + "/mnt:" + std::to_string(mounts.st_ino);
}

void check_folder_prefix(std::string_view prefix, std::string_view owner) {
    if (prefix.empty() || !std::all_of(prefix.begin(), prefix.end(), [](char c) {
            return std::isalnum(static_cast<unsigned char>(c)) || c == '-';
        })) {
        throw std::invalid_argument(std::string(owner) + ": prefix '" + std::string(prefix) +
                                    "' is not letters, digits and '-'");
    }
}

std::string make_private_folder(const std::string& start, std::string_view owner) {
    const std::string pattern = start + "-XXXXXX";
    std::vector<char> name(pattern.begin(), pattern.end());
    name.push_back('\0');
    if (!::mkdtemp(name.data())) {
        throw std::runtime_error(std::string(owner) + ": cannot make " + pattern + ": " +
                                 std::strerror(errno));
    }
    return name.data();
}

LocalFolder::LocalFolder(std::string_view prefix) {
    check_folder_prefix(prefix, "local folder");
    remove_abandoned_folders(runtime_root(), "tessera-", holds_dead_sockets_only);
    path_ = make_private_folder(runtime_root() + "/tessera-" + std::string(prefix), "local folder");
}

LocalFolder::~LocalFolder() {
    std::error_code error;
    std::filesystem::remove_all(path_, error);
    if (error) spdlog::warn("local folder {}: cannot remove it: {}", path_, error.message());
}

std::string LocalFolder::endpoint(std::string_view name) const {
    return std::string(ipc_scheme) + path_ + "/" + std::string(name);
}

std::string local_password(std::string_view secret_key) {
    if (secret_key.empty()) throw std::invalid_argument("local_password: an empty secret key");
    if (sodium_init() < 0) throw std::runtime_error("libsodium cannot initialize");
    std::array<unsigned char, 32> digest{};
    crypto_generichash(digest.data(), digest.size(),
                       reinterpret_cast<const unsigned char*>(secret_key.data()), secret_key.size(),
                       reinterpret_cast<const unsigned char*>(password_purpose.data()),
                       password_purpose.size());
    std::array<char, 41> text{};
    zmq_z85_encode(text.data(), digest.data(), digest.size());
    sodium_memzero(digest.data(), digest.size());
    return std::string(text.data(), 40);
}

void make_plain_server(zmq::socket_t& socket, std::string_view zap_domain) {
    // libzmq lets no PLAIN client in without a ZAP handler's answer, so
    // the context's handler is the one judge, as for CURVE.
    if (zap_domain.empty()) throw std::invalid_argument("make_plain_server: an empty ZAP domain");
    socket.set(zmq::sockopt::plain_server, true);
    socket.set(zmq::sockopt::zap_domain, std::string(zap_domain));
    socket.set(zmq::sockopt::handshake_ivl, handshake_ms);
}

void make_plain_client(zmq::socket_t& socket, std::string_view user, std::string_view password) {
    if (user.empty() || password.empty()) {
        throw std::invalid_argument("make_plain_client: an empty user name or password");
    }
    socket.set(zmq::sockopt::plain_username, std::string(user));
    socket.set(zmq::sockopt::plain_password, std::string(password));
    socket.set(zmq::sockopt::handshake_ivl, handshake_ms);
}

bool locally_reachable(std::string_view endpoint, std::string_view host) {
    if (!endpoint.starts_with(ipc_scheme) || host.empty() || host != host_identity()) return false;
    const std::string path(endpoint.substr(ipc_scheme.size()));
    struct stat file {};
    return ::stat(path.c_str(), &file) == 0 && S_ISSOCK(file.st_mode) &&
           ::access(path.c_str(), W_OK) == 0;
}

}  // namespace tessera::transport
