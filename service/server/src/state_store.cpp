#include "tessera/server/state_store.hpp"

#include <SQLiteCpp/SQLiteCpp.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <map>
#include <set>
#include <stdexcept>

namespace tessera::server {

namespace {

std::int64_t to_ms(WallTime time) {
    return std::chrono::duration_cast<std::chrono::milliseconds>(time.time_since_epoch()).count();
}

WallTime from_ms(std::int64_t ms) { return WallTime(std::chrono::milliseconds(ms)); }

std::string pipe_names(const std::vector<PipeName>& named) {
    std::string out;
    for (const auto& pipe : named) {
        if (!out.empty()) out += ' ';
        out += to_string(pipe);
    }
    return out;
}

std::vector<PipeName> parse_pipe_names(const std::string& text) {
    std::vector<PipeName> out;
    std::size_t start = 0;
    while (start < text.size()) {
        const auto space = text.find(' ', start);
        out.push_back(parse_pipe_name(text.substr(start, space - start)));
        if (space == std::string::npos) break;
        start = space + 1;
    }
    return out;
}

constexpr const char* schema = R"sql(
CREATE TABLE IF NOT EXISTS applications (
    id TEXT PRIMARY KEY, name TEXT NOT NULL UNIQUE, key_hash TEXT NOT NULL,
    created_ms INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS reservations (
    id TEXT PRIMARY KEY, application TEXT NOT NULL, pipes INTEGER NOT NULL,
    named TEXT NOT NULL, start_ms INTEGER NOT NULL, end_ms INTEGER NOT NULL,
    lend INTEGER NOT NULL DEFAULT 0);
CREATE TABLE IF NOT EXISTS sessions (
    id TEXT PRIMARY KEY, application TEXT NOT NULL, record BLOB NOT NULL);
CREATE TABLE IF NOT EXISTS counters (name TEXT PRIMARY KEY, value INTEGER NOT NULL);
)sql";

}  // namespace

struct StateStore::Impl {
    std::string location;
    SQLite::Database db;
    // Counter values as given out; the database follows.
    std::map<std::string, std::uint64_t> counters;
    // Writes that failed and wait for flush(): session records by id
    // (nothing: a removal), counters by name.
    std::map<std::string, std::optional<v1::StoredSession>> sessions_waiting;
    std::set<std::string> counters_waiting;
    std::optional<std::string> fault;

    explicit Impl(const std::filesystem::path& file)
        : location(file.empty() ? ":memory:" : file.string()),
          db(location, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE) {
        // WAL: a commit is one append, and a reader never waits for it.
        // synchronous=NORMAL keeps every commit across a killed process
        // (the WAL is in the OS's hands once written); only a power loss
        // may take the last ones, which is why keys and reservations are
        // written with FULL.
        db.exec("PRAGMA journal_mode=WAL");
        db.exec("PRAGMA synchronous=NORMAL");
        db.exec(schema);
        // A store written before reservations lent: theirs lend nothing.
        SQLite::Statement columns(db, "SELECT name FROM pragma_table_info('reservations')");
        bool lend = false;
        while (columns.executeStep()) lend = lend || columns.getColumn(0).getString() == "lend";
        if (!lend) db.exec("ALTER TABLE reservations ADD COLUMN lend INTEGER NOT NULL DEFAULT 0");
        SQLite::Statement query(db, "SELECT name, value FROM counters");
        while (query.executeStep()) {
            counters[query.getColumn(0).getString()] =
                static_cast<std::uint64_t>(query.getColumn(1).getInt64());
        }
    }

    template <typename F>
    auto guarded(const std::string& what, F&& f) const {
        try {
            return f();
        } catch (const SQLite::Exception& e) {
            throw std::runtime_error(
                fmt::format("state store {}: {}: {}", location, what, e.what()));
        }
    }

    // Runs a write; false, with the fault kept, when it failed.
    template <typename F>
    bool attempt(const std::string& what, F&& write) {
        try {
            write();
        } catch (const std::exception& e) {
            if (!fault) spdlog::error("state store {}: {}: {}", location, what, e.what());
            fault = fmt::format("{}: {}", what, e.what());
            return false;
        }
        if (sessions_waiting.empty() && counters_waiting.empty() && fault) {
            spdlog::info("state store {}: writable again", location);
            fault.reset();
        }
        return true;
    }

    // A write that must be on disk before it is answered.
    template <typename F>
    bool durable(const std::string& what, F&& write) {
        return attempt(what, [&] {
            db.exec("PRAGMA synchronous=FULL");
            try {
                write();
            } catch (...) {
                db.exec("PRAGMA synchronous=NORMAL");
                throw;
            }
            db.exec("PRAGMA synchronous=NORMAL");
        });
    }

    void write_session(const std::string& id, const std::optional<v1::StoredSession>& record) {
        if (record) {
            const std::string bytes = record->SerializeAsString();
            SQLite::Statement insert(
                db,
                "INSERT INTO sessions (id, application, record) VALUES (?, "
                "?, ?) ON CONFLICT(id) DO UPDATE SET record = excluded.record");
            insert.bind(1, id);
            insert.bind(2, record->request().application());
            insert.bind(3, bytes.data(), static_cast<int>(bytes.size()));
            insert.exec();
        } else {
            SQLite::Statement remove(db, "DELETE FROM sessions WHERE id = ?");
            remove.bind(1, id);
            remove.exec();
        }
    }

    void write_counter(const std::string& name) {
        SQLite::Statement set(db,
                              "INSERT INTO counters (name, value) VALUES (?, ?) "
                              "ON CONFLICT(name) DO UPDATE SET value = excluded.value");
        set.bind(1, name);
        set.bind(2, static_cast<int64_t>(counters.at(name)));
        set.exec();
    }

    void session(const std::string& id, std::optional<v1::StoredSession> record) {
        sessions_waiting.erase(id);
        if (!attempt("write session " + id, [&] { write_session(id, record); })) {
            sessions_waiting[id] = std::move(record);
        }
    }
};

StateStore::StateStore(const std::filesystem::path& file) {
    try {
        impl_ = std::make_unique<Impl>(file);
    } catch (const SQLite::Exception& e) {
        throw std::runtime_error(fmt::format("state store {}: cannot open: {}",
                                             file.empty() ? ":memory:" : file.string(), e.what()));
    }
}

StateStore::~StateStore() = default;

const std::string& StateStore::location() const { return impl_->location; }

bool StateStore::put_application(const StoredApplication& application) {
    return impl_->durable("put application " + application.id, [&] {
        SQLite::Statement insert(impl_->db,
                                 "INSERT INTO applications (id, name, key_hash, created_ms) "
                                 "VALUES (?, ?, ?, ?) ON CONFLICT(id) DO UPDATE SET "
                                 "name = excluded.name, key_hash = excluded.key_hash");
        insert.bind(1, application.id);
        insert.bind(2, application.name);
        insert.bind(3, application.key_hash);
        insert.bind(4, static_cast<int64_t>(to_ms(application.created)));
        insert.exec();
    });
}

std::vector<StoredApplication> StateStore::applications() const {
    return impl_->guarded("read applications", [&] {
        std::vector<StoredApplication> out;
        SQLite::Statement query(impl_->db,
                                "SELECT id, name, key_hash, created_ms FROM applications "
                                "ORDER BY rowid");
        while (query.executeStep()) {
            out.push_back({query.getColumn(0).getString(), query.getColumn(1).getString(),
                           query.getColumn(2).getString(), from_ms(query.getColumn(3).getInt64())});
        }
        return out;
    });
}

bool StateStore::put_reservation(const ReservationEntry& reservation) {
    return impl_->durable("put reservation " + reservation.id, [&] {
        SQLite::Statement insert(
            impl_->db,
            "INSERT OR REPLACE INTO reservations (id, application, pipes, named, start_ms, end_ms, "
            "lend) VALUES (?, ?, ?, ?, ?, ?, ?)");
        insert.bind(1, reservation.id);
        insert.bind(2, reservation.application);
        insert.bind(3, static_cast<int64_t>(reservation.pipes));
        insert.bind(4, pipe_names(reservation.named));
        insert.bind(5, static_cast<int64_t>(to_ms(reservation.start)));
        insert.bind(6, static_cast<int64_t>(to_ms(reservation.end)));
        insert.bind(7, static_cast<int>(reservation.lend));
        insert.exec();
    });
}

bool StateStore::remove_reservation(const std::string& id) {
    return impl_->durable("remove reservation " + id, [&] {
        SQLite::Statement remove(impl_->db, "DELETE FROM reservations WHERE id = ?");
        remove.bind(1, id);
        remove.exec();
    });
}

std::vector<ReservationEntry> StateStore::reservations() const {
    return impl_->guarded("read reservations", [&] {
        std::vector<ReservationEntry> out;
        SQLite::Statement query(impl_->db,
                                "SELECT id, application, pipes, named, start_ms, end_ms, lend "
                                "FROM reservations ORDER BY rowid");
        while (query.executeStep()) {
            ReservationEntry entry;
            entry.id = query.getColumn(0).getString();
            entry.application = query.getColumn(1).getString();
            entry.pipes = static_cast<std::uint32_t>(query.getColumn(2).getInt64());
            entry.named = parse_pipe_names(query.getColumn(3).getString());
            entry.start = from_ms(query.getColumn(4).getInt64());
            entry.end = from_ms(query.getColumn(5).getInt64());
            const int lend = query.getColumn(6).getInt();
            if (lend < static_cast<int>(Lend::none) || lend > static_cast<int>(Lend::never_mind)) {
                throw std::runtime_error(fmt::format(
                    "reservation {}: lend {}: expected 0 (none), 1 (until needed) or 2 (never "
                    "mind)",
                    entry.id, lend));
            }
            entry.lend = static_cast<Lend>(lend);
            out.push_back(std::move(entry));
        }
        return out;
    });
}

void StateStore::put_session(const v1::StoredSession& session) {
    impl_->session(session.id(), session);
}

void StateStore::remove_session(const std::string& id) { impl_->session(id, std::nullopt); }

std::vector<v1::StoredSession> StateStore::sessions() const {
    return impl_->guarded("read sessions", [&] {
        std::vector<v1::StoredSession> out;
        SQLite::Statement query(impl_->db, "SELECT id, record FROM sessions ORDER BY rowid");
        while (query.executeStep()) {
            const auto record = query.getColumn(1);
            v1::StoredSession session;
            if (!session.ParseFromArray(record.getBlob(), record.getBytes())) {
                throw std::runtime_error("session " + query.getColumn(0).getString() +
                                         ": the stored record does not parse");
            }
            out.push_back(std::move(session));
        }
        return out;
    });
}

std::uint64_t StateStore::next(const std::string& counter) {
    const std::uint64_t value = ++impl_->counters[counter];
    impl_->counters_waiting.erase(counter);
    if (!impl_->attempt("next " + counter, [&] { impl_->write_counter(counter); })) {
        impl_->counters_waiting.insert(counter);
    }
    return value;
}

std::uint64_t StateStore::current(const std::string& counter) const {
    const auto found = impl_->counters.find(counter);
    return found == impl_->counters.end() ? 0 : found->second;
}

bool StateStore::flush() {
    auto& impl = *impl_;
    for (auto it = impl.counters_waiting.begin(); it != impl.counters_waiting.end();) {
        const std::string name = *it;
        if (!impl.attempt("next " + name, [&] { impl.write_counter(name); })) return false;
        it = impl.counters_waiting.erase(it);
    }
    for (auto it = impl.sessions_waiting.begin(); it != impl.sessions_waiting.end();) {
        const std::string id = it->first;
        if (!impl.attempt("write session " + id, [&] { impl.write_session(id, it->second); })) {
            return false;
        }
        it = impl.sessions_waiting.erase(it);
    }
    if (impl.fault) {
        spdlog::info("state store {}: writable again, every waiting write written", impl.location);
        impl.fault.reset();
    }
    return true;
}

const std::optional<std::string>& StateStore::fault() const { return impl_->fault; }

}  // namespace tessera::server
