// Local links: a private folder, a host identity, and PLAIN credentials
// that the ZapHandler judges as it judges CURVE keys.
#include "tessera/transport/local_link.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "tessera/transport/curve.hpp"
#include "tessera/transport/message.hpp"
#include "tessera/transport/zap_handler.hpp"
#include "tessera/v1/frame_transfer.pb.h"

namespace tessera::transport {
namespace {

// A message that is let in arrives within milliseconds; one that is not
// never does, and this is how long the test waits to say so.
constexpr int receive_timeout_ms = 1500;

v1::PixelRect rect(int w) {
    v1::PixelRect r;
    r.set_w(w);
    return r;
}

// A PLAIN inbox in a private folder that lets in `user` with `password`.
struct LocalInbox {
    zmq::context_t context;
    ZapHandler zap{context};
    LocalFolder folder{"test"};
    zmq::socket_t in{context, zmq::socket_type::pull};
    std::string endpoint = folder.endpoint("inbox");

    LocalInbox(const std::string& user, const std::string& password) {
        zap.allow_plain("local", user, password, "peer a1");
        in.set(zmq::sockopt::linger, 0);
        in.set(zmq::sockopt::rcvtimeo, receive_timeout_ms);
        make_plain_server(in, "local");
        in.bind(endpoint);
    }

    // Sends one message as `user` with `password`; returns who the inbox
    // says sent it, or nothing when it never came.
    std::optional<std::string> send_as(const std::string& user, const std::string& password) {
        zmq::socket_t out{context, zmq::socket_type::push};
        out.set(zmq::sockopt::linger, 0);
        make_plain_client(out, user, password);
        out.connect(endpoint);
        send(out, Message<v1::PixelRect>{rect(7), {}, {}});
        try {
            auto got = receive<v1::PixelRect>(in, ReceiveLimits{});
            EXPECT_EQ(got.header.w(), 7);
            return got.sender;
        } catch (const std::exception&) {
            return std::nullopt;
        }
    }
};

TEST(LocalLink, HostIdentityIsStableAndNamesTheBootAndTheMountNamespace) {
    const std::string host = host_identity();
    ASSERT_FALSE(host.empty()) << "this test runs on Linux with /proc";
    EXPECT_EQ(host, host_identity());
    EXPECT_NE(host.find("/mnt:"), std::string::npos) << host;
}

TEST(LocalLink, FolderIsPrivateToItsUserAndGoesWithItsOwner) {
    std::string path;
    {
        LocalFolder folder("test");
        path = folder.path();
        struct stat info {};
        ASSERT_EQ(::stat(path.c_str(), &info), 0);
        EXPECT_TRUE(S_ISDIR(info.st_mode));
        EXPECT_EQ(info.st_mode & 0777, 0700u) << "only its owner may enter it";
        EXPECT_EQ(folder.endpoint("inbox"), "ipc://" + path + "/inbox");
        std::filesystem::create_directory(path + "/left-behind");
    }
    EXPECT_FALSE(std::filesystem::exists(path)) << "removed with what was in it";
}

// A Unix socket bound at `path`; listening, or closed again at once, as a
// killed process leaves its socket file.
int unix_socket(const std::filesystem::path& path, bool listening) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    EXPECT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0);
    if (listening) {
        EXPECT_EQ(::listen(fd, 1), 0);
        return fd;
    }
    ::close(fd);
    return -1;
}

TEST(LocalLink, AFolderLeftByAKilledProcessGoesWhenTheNextIsMade) {
    namespace fs = std::filesystem;
    const fs::path root =
        fs::temp_directory_path() / ("tessera-sweep-test-" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    const char* saved = std::getenv("XDG_RUNTIME_DIR");
    const std::string previous = saved ? saved : "";
    ::setenv("XDG_RUNTIME_DIR", root.c_str(), 1);
    const auto old = fs::file_time_type::clock::now() - std::chrono::minutes(2);
    auto folder = [&](const std::string& name) {
        fs::create_directory(root / name);
        return root / name;
    };
    unix_socket(folder("tessera-dead-a1") / "inbox", false);
    const int live = unix_socket(folder("tessera-live-b2") / "inbox", true);
    unix_socket(folder("tessera-young-c3") / "inbox", false);
    std::ofstream(folder("tessera-notes-d4") / "notes") << "not a socket";
    unix_socket(folder("other-e5") / "inbox", false);
    for (const char* name :
         {"tessera-dead-a1", "tessera-live-b2", "tessera-notes-d4", "other-e5"}) {
        fs::last_write_time(root / name, old);
    }
    {
        LocalFolder made("test");
        EXPECT_FALSE(fs::exists(root / "tessera-dead-a1")) << "its socket refuses connections";
        EXPECT_TRUE(fs::exists(root / "tessera-live-b2")) << "someone listens on it";
        EXPECT_TRUE(fs::exists(root / "tessera-young-c3")) << "its owner may not have bound yet";
        EXPECT_TRUE(fs::exists(root / "tessera-notes-d4")) << "it holds more than sockets";
        EXPECT_TRUE(fs::exists(root / "other-e5")) << "not a folder of ours";
    }
    ::close(live);
    if (saved) {
        ::setenv("XDG_RUNTIME_DIR", previous.c_str(), 1);
    } else {
        ::unsetenv("XDG_RUNTIME_DIR");
    }
    fs::remove_all(root);
}

TEST(LocalLink, FolderRefusesAPrefixThatIsNoName) {
    EXPECT_THROW(LocalFolder("../escape"), std::invalid_argument);
    EXPECT_THROW(LocalFolder(""), std::invalid_argument);
}

TEST(LocalLink, PasswordIsDerivedFromTheSecretKeyAlone) {
    const CurveKeys a = make_curve_keys();
    const CurveKeys b = make_curve_keys();
    EXPECT_EQ(local_password(a.secret_key), local_password(a.secret_key));
    EXPECT_NE(local_password(a.secret_key), local_password(b.secret_key));
    EXPECT_NE(local_password(a.secret_key), a.public_key);
    EXPECT_EQ(local_password(a.secret_key).size(), 40u);
    EXPECT_THROW(local_password(""), std::invalid_argument);
}

TEST(LocalLink, TheRightPasswordIsLetInAndNamedTheWrongOneIsNot) {
    LocalInbox inbox("client-key", "secret");
    EXPECT_EQ(inbox.send_as("client-key", "secret"), "peer a1");
    EXPECT_EQ(inbox.send_as("client-key", "secreT"), std::nullopt);
    EXPECT_EQ(inbox.send_as("someone-else", "secret"), std::nullopt);
    EXPECT_EQ(inbox.zap.refused(), 2u);
    inbox.zap.forget("local", "client-key");
    EXPECT_EQ(inbox.send_as("client-key", "secret"), std::nullopt) << "forgotten";
}

TEST(LocalLink, ASocketIsReachableOnlyFromItsOwnHostWhileItIsThere) {
    LocalInbox inbox("client-key", "secret");
    const std::string host = host_identity();
    EXPECT_TRUE(locally_reachable(inbox.endpoint, host));
    EXPECT_FALSE(locally_reachable(inbox.endpoint, host + "x")) << "another container";
    EXPECT_FALSE(locally_reachable(inbox.endpoint, ""));
    EXPECT_FALSE(locally_reachable(inbox.folder.endpoint("nobody"), host));
    EXPECT_FALSE(locally_reachable("ipc://" + inbox.folder.path(), host)) << "a folder";
    EXPECT_FALSE(locally_reachable("tcp://127.0.0.1:5555", host));
}

}  // namespace
}  // namespace tessera::transport
