// Local links: a private folder, a host identity, and PLAIN credentials
// that the ZapHandler judges as it judges CURVE keys.
#include "tessera/transport/local_link.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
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
