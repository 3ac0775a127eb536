// The server's durable state: applications with their key hashes,
// reservations, sessions with their configs, scenes and cameras, and the
// counters ids are drawn from. One SQLite database in WAL mode, written
// through on every change, so a restart, also after `kill -9`, finds what
// was accepted. Owned by the control loop, the only writer.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "tessera/server/reservation_book.hpp"
#include "tessera/v1/service.pb.h"
#include "tessera/v1/state.pb.h"

namespace tessera::server {

struct StoredApplication {
    std::string id;
    std::string name;
    std::string key_hash;
    WallTime created;
};

class StateStore {
public:
    // Opens (creating) `file`; empty: an in-memory database, nothing kept
    // past the process. Throws std::runtime_error naming the file.
    explicit StateStore(const std::filesystem::path& file);
    ~StateStore();
    StateStore(const StateStore&) = delete;
    StateStore& operator=(const StateStore&) = delete;

    // The database file, or ":memory:".
    const std::string& location() const;

    void put_application(const StoredApplication& application);
    std::vector<StoredApplication> applications() const;  // in creation order

    void put_reservation(const ReservationEntry& reservation);
    void remove_reservation(const std::string& id);
    std::vector<ReservationEntry> reservations() const;

    void put_session(const v1::StoredSession& session);
    void remove_session(const std::string& id);
    std::vector<v1::StoredSession> sessions() const;  // in creation order

    // 1, 2, 3, ... per counter name, never the same number twice, also
    // across restarts.
    std::uint64_t next(const std::string& counter);
    // The last number next() gave; 0 before the first.
    std::uint64_t current(const std::string& counter) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::server
