// Links between processes of one host and one user, without CurveZMQ's
// encryption: ipc:// sockets in a folder that only its owner may enter
// (0700), and ZMQ PLAIN credentials that name the sender to the context's
// ZapHandler, as CURVE keys do over TCP. Frame parts are nearly all the
// bytes a session moves; between processes of one user on one host the
// kernel already keeps them from everyone else, so encrypting them would
// cost time and protect nothing (CURVE runs at about 1 GB/s on one core).
//
// Who may use such a socket: processes of the folder owner's user (the
// kernel's rule for the folder) that give a user name and password the
// socket's ZAP domain allows (the receiver's rule for the message).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <zmq.hpp>

namespace tessera::transport {

// This process's view of the host: the kernel's boot id and the mount
// namespace. Two processes with the same identity resolve a path to the
// same file, so one's ipc socket is the other's; processes in different
// containers of one host have different identities.
std::string host_identity();

// A private folder for ipc sockets, made with mkdtemp (0700) under
// $XDG_RUNTIME_DIR, or /tmp where that is unset, and removed with what is
// in it when the object goes. A process killed before that leaves its
// folder; making a folder removes those of this user there that are older
// than a minute and hold only sockets nobody listens on.
class LocalFolder {
public:
    // `prefix` names the owner in the folder's name (letters, digits, '-').
    // Throws std::runtime_error naming the folder when it cannot be made,
    // std::invalid_argument for a prefix with other characters.
    explicit LocalFolder(std::string_view prefix);
    ~LocalFolder();
    LocalFolder(const LocalFolder&) = delete;
    LocalFolder& operator=(const LocalFolder&) = delete;

    const std::string& path() const { return path_; }
    // "ipc://FOLDER/NAME".
    std::string endpoint(std::string_view name) const;

private:
    std::string path_;
};

// Throws std::invalid_argument, naming `owner`, for a folder name prefix
// that is empty or holds other than letters, digits and '-'.
void check_folder_prefix(std::string_view prefix, std::string_view owner);

// Makes the folder START-XXXXXX with mkdtemp (0700, only its owner may
// enter) and returns its path; throws std::runtime_error naming `owner`
// and the folder when it cannot.
std::string make_private_folder(const std::string& start, std::string_view owner);

// Removes what processes of this user killed before they could clean up
// left under `root`: the folders named PREFIX*, of this user, older than a
// minute (a younger one may not be set up yet), that `abandoned` says
// their owner has gone from. Anything else is left alone; what cannot be
// removed is logged, never thrown.
void remove_abandoned_folders(const std::string& root, std::string_view prefix,
                              const std::function<bool(const std::filesystem::path&)>& abandoned);

// The password a client whose CURVE secret key is `secret_key` gives on
// local links: derived from that key (BLAKE2b), so whoever made the key
// knows it and whoever has only the public key does not. The user name
// that goes with it is the client's CURVE public key.
std::string local_password(std::string_view secret_key);

// Makes `socket` a PLAIN server whose clients the ZapHandler of its
// context checks against the credentials it allows for `zap_domain`; call
// before bind.
void make_plain_server(zmq::socket_t& socket, std::string_view zap_domain);
// Makes `socket` a PLAIN client; call before connect.
void make_plain_client(zmq::socket_t& socket, std::string_view user, std::string_view password);

// True when `endpoint` is an ipc:// socket this process may connect to:
// `host` (the listener's host_identity()) is this process's, and the
// socket's file is there and writable for this user. Anything else (a
// listener in another container, another user's folder, a tcp:// address)
// is reached over TCP with CURVE.
bool locally_reachable(std::string_view endpoint, std::string_view host);

}  // namespace tessera::transport
