#include "process.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "child_process.hpp"
#include "resident_memory.hpp"

namespace tessera::integration {

Process::Process(std::vector<std::string> argv, const std::filesystem::path& out,
                 const std::filesystem::path& err)
    // A test that crashes runs no destructor: its children stop with it
    // (SIGTERM, so that a server still stops its agents).
    : pid_(support::spawn(std::move(argv), out, err, SIGTERM)) {}

Process::~Process() {
    if (status_) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
}

void Process::signal(int number) const {
    if (!status_) kill(pid_, number);
}

int free_port() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t size = sizeof address;
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&address), size) != 0 ||
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) != 0) {
        if (fd >= 0) ::close(fd);
        throw std::runtime_error("no free port");
    }
    ::close(fd);
    return ntohs(address.sin_port);
}

std::optional<int> Process::wait_for_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!status_) {
        int status = 0;
        if (waitpid(pid_, &status, WNOHANG) == pid_) {
            status_ = status;
            break;
        }
        if (std::chrono::steady_clock::now() >= deadline) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return status_;
}

std::string read_text(const std::filesystem::path& path) {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

namespace {

// One folder per test; a parameterized test's name has slashes, which
// would make it folders in folders.
std::filesystem::path folder_of(const ::testing::TestInfo& info) {
    std::string name =
        "tessera-" + std::to_string(getpid()) + "-" + info.test_suite_name() + "-" + info.name();
    std::replace(name.begin(), name.end(), '/', '-');
    return std::filesystem::path(::testing::TempDir()) / name;
}

// A passing test's folder goes with it; a failing one's stays, with the
// logs that say why.
class RemovePassedFolders : public ::testing::EmptyTestEventListener {
    void OnTestEnd(const ::testing::TestInfo& info) override {
        if (!info.result()->Passed()) return;
        std::error_code ignored;
        std::filesystem::remove_all(folder_of(info), ignored);
    }
};

// gtest owns the listener once appended; every test binary that makes
// test folders links this file.
const bool removes_passed_folders = [] {
    ::testing::UnitTest::GetInstance()->listeners().Append(new RemovePassedFolders);
    return true;
}();

}  // namespace

std::filesystem::path test_folder() {
    const auto folder = folder_of(*::testing::UnitTest::GetInstance()->current_test_info());
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder);
    return folder;
}

bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!done()) {
        if (std::chrono::steady_clock::now() >= deadline) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return true;
}

std::size_t rss_bytes(pid_t pid) {
    const auto bytes = support::resident_bytes(pid);
    if (!bytes) ADD_FAILURE() << "no VmRSS in /proc/" << pid << "/status";
    return bytes.value_or(0);
}

}  // namespace tessera::integration

namespace tessera::integration {

std::vector<pid_t> children_of(pid_t pid) {
    std::vector<pid_t> out;
    for (const auto& task :
         std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
        std::istringstream list(read_text(task.path() / "children"));
        for (pid_t child; list >> child;) out.push_back(child);
    }
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace tessera::integration
