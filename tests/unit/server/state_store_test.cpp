// The state store keeps what it is given across reopening the file.
#include "tessera/server/state_store.hpp"

#include <SQLiteCpp/SQLiteCpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace tessera::server {
namespace {

namespace fs = std::filesystem;

class StateStoreFile : public ::testing::Test {
protected:
    void SetUp() override {
        folder_ = fs::temp_directory_path() /
                  ("tessera-state-" + std::to_string(::getpid()) + "-" +
                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(folder_);
        fs::create_directories(folder_);
    }
    void TearDown() override { fs::remove_all(folder_); }
    fs::path file() const { return folder_ / "tessera.db"; }

    fs::path folder_;
};

v1::StoredSession session(const std::string& id, const std::string& application) {
    v1::StoredSession out;
    out.set_id(id);
    out.mutable_request()->set_application(application);
    out.mutable_request()->set_config_name("2D-2.eqc");
    out.mutable_request()->set_config_text("config text");
    out.mutable_camera()->mutable_position()->set_z(3.5);
    out.set_state(v1::SESSION_STATE_RUNNING);
    return out;
}

TEST_F(StateStoreFile, KeepsEverythingAcrossReopening) {
    const WallTime created = WallTime(std::chrono::milliseconds(1'800'000'000'123));
    {
        StateStore store(file());
        EXPECT_EQ(store.location(), file().string());
        EXPECT_TRUE(store.put_application({"a1", "viz", "hash-1", created}));
        EXPECT_TRUE(store.put_application({"a2", "lab", "hash-2", created}));
        ReservationEntry reservation;
        reservation.id = "r1";
        reservation.application = "a1";
        reservation.named = {{"w1", 0}, {"w/2", 3}};
        reservation.start = created;
        reservation.end = created + std::chrono::hours(1);
        reservation.lend = Lend::until_needed;
        EXPECT_TRUE(store.put_reservation(reservation));
        store.put_session(session("s1", "a1"));
        store.put_session(session("s2", "a2"));
        auto changed = session("s1", "a1");
        changed.mutable_camera()->mutable_position()->set_z(7);
        store.put_session(changed);
        EXPECT_EQ(store.next("session"), 1u);
        EXPECT_EQ(store.next("session"), 2u);
        EXPECT_EQ(store.current("session"), 2u);
        EXPECT_EQ(store.current("reservation"), 0u);
    }
    StateStore store(file());
    const auto applications = store.applications();
    ASSERT_EQ(applications.size(), 2u);
    EXPECT_EQ(applications[0].id, "a1");
    EXPECT_EQ(applications[0].name, "viz");
    EXPECT_EQ(applications[0].key_hash, "hash-1");
    EXPECT_EQ(applications[0].created, created);
    const auto reservations = store.reservations();
    ASSERT_EQ(reservations.size(), 1u);
    EXPECT_EQ(reservations[0].named, (std::vector<PipeName>{{"w1", 0}, {"w/2", 3}}));
    EXPECT_EQ(reservations[0].end, created + std::chrono::hours(1));
    EXPECT_EQ(reservations[0].lend, Lend::until_needed);
    const auto sessions = store.sessions();
    ASSERT_EQ(sessions.size(), 2u);
    // Updated in place: creation order stays.
    EXPECT_EQ(sessions[0].id(), "s1");
    EXPECT_EQ(sessions[0].camera().position().z(), 7);
    EXPECT_EQ(sessions[1].request().application(), "a2");
    EXPECT_EQ(store.next("session"), 3u);

    store.remove_session("s1");
    EXPECT_TRUE(store.remove_reservation("r1"));
    EXPECT_EQ(store.sessions().size(), 1u);
    EXPECT_TRUE(store.reservations().empty());
}

TEST_F(StateStoreFile, ReadsAStoreFromBeforeReservationsLent) {
    {
        SQLite::Database old(file().string(), SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
        old.exec(
            "CREATE TABLE reservations (id TEXT PRIMARY KEY, application TEXT NOT NULL, "
            "pipes INTEGER NOT NULL, named TEXT NOT NULL, start_ms INTEGER NOT NULL, "
            "end_ms INTEGER NOT NULL);"
            "INSERT INTO reservations VALUES ('r1', 'a1', 2, '', 1000, 2000);");
    }
    StateStore store(file());
    const auto reservations = store.reservations();
    ASSERT_EQ(reservations.size(), 1u);
    EXPECT_EQ(reservations[0].pipes, 2u);
    EXPECT_EQ(reservations[0].lend, Lend::none);
    ReservationEntry lending = reservations[0];
    lending.id = "r2";
    lending.lend = Lend::never_mind;
    EXPECT_TRUE(store.put_reservation(lending));
    EXPECT_EQ(store.reservations().at(1).lend, Lend::never_mind);
}

TEST_F(StateStoreFile, UsesWriteAheadLogging) {
    { StateStore store(file()); }
    // The mode is the file's: a second connection sees it.
    StateStore again(file());
    EXPECT_TRUE(again.put_application({"a1", "viz", "h", WallTime{}}));
    EXPECT_TRUE(fs::exists(folder_ / "tessera.db-wal"));
}

TEST(StateStore, InMemoryKeepsNothingAfterwards) {
    {
        StateStore store({});
        EXPECT_EQ(store.location(), ":memory:");
        EXPECT_TRUE(store.put_application({"a1", "viz", "h", WallTime{}}));
        EXPECT_EQ(store.applications().size(), 1u);
    }
    StateStore store({});
    EXPECT_TRUE(store.applications().empty());
}

TEST(StateStore, ANamedErrorWhenTheFileCannotBeOpened) {
    try {
        StateStore store("/proc/no-such-folder/tessera.db");
        FAIL() << "opened";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("/proc/no-such-folder/tessera.db"), std::string::npos);
    }
}

}  // namespace
}  // namespace tessera::server
