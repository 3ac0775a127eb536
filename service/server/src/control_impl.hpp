// The control server's insides, shared by the files that hold its jobs:
// one loop, one owner of the sessions, the inventory, the applications and
// the reservations, with each job's methods in a file of its own. Private
// to the server library.
#pragma once

#include <google/protobuf/timestamp.pb.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>
#include <zmq.hpp>

#include "tessera/core/planner.hpp"
#include "tessera/server/calendar_clock.hpp"
#include "tessera/server/caller.hpp"
#include "tessera/server/control_server.hpp"
#include "tessera/server/frame_broker.hpp"
#include "tessera/server/inventory.hpp"
#include "tessera/server/key_table.hpp"
#include "tessera/server/pipe_turns.hpp"
#include "tessera/server/placement.hpp"
#include "tessera/server/protocol.hpp"
#include "tessera/server/reservation_book.hpp"
#include "tessera/server/session.hpp"
#include "tessera/server/state_store.hpp"
#include "tessera/transport/curve.hpp"
#include "tessera/transport/local_link.hpp"
#include "tessera/transport/zap_handler.hpp"
#include "tessera/v1/agent.pb.h"

namespace tessera::server {
namespace v1 = tessera::v1;

inline constexpr std::chrono::milliseconds poll_period{100};
// Render clients that do not accept a task within this are gone.
inline constexpr int task_send_timeout_ms = 5000;
// Queued sessions are tried again at least this often, so that one waiting
// for a reservation to begin starts when it does.
inline constexpr std::chrono::milliseconds admission_period{1000};
// Frame numbers a session reserves in the state store at a time: a store
// write every 1024 frames, and a resumed session's numbers jump by at
// most that.
inline constexpr std::uint64_t frame_number_block = 1024;

// The ZAP domains of this server's CURVE sockets and the users it names.
inline constexpr const char* agents_domain = "agents";
inline constexpr const char* reports_domain = "reports";
// The PLAIN report inbox for render clients on this host and user.
inline constexpr const char* local_reports_domain = "reports-local";
inline constexpr const char* agent_user = "agent";
inline constexpr const char* operator_user = "operator";

// ---- values of the control messages (control_messages.cpp) ---------------
v1::RefusalCode refusal_code(Refusal refusal);
// "host" of "tcp://host:port"; empty when it has none.
std::string host_of(const std::string& endpoint);
core::Camera to_camera(const v1::CameraSpec& spec);
v1::CameraSpec to_spec(const core::Camera& camera);
// A reservation's Lend from the wire (LEND_UNSPECIFIED: none); throws
// FieldError naming `lend` for a value that is none of them.
Lend to_lend(v1::Lend lend);
v1::Lend to_wire(Lend lend);
// An application's name: 1 to 64 of A-Z a-z 0-9 _ . -, first a letter or digit.
bool plain_name(const std::string& name);
// `text` with every byte that is not part of valid UTF-8 replaced by '?':
// a reason quotes what came, and a protobuf string must be UTF-8.
std::string utf8(const std::string& text);
// The agent plane's keys of `token`; throws std::invalid_argument for none.
transport::JoinKeys join_keys_of(const std::string& token);
// Whether only an agent may send `message` (the operator sends the rest).
bool is_agent_message(const v1::AgentMessage& message);

struct ControlServer::Impl {
    ControlServerOptions options;
    zmq::context_t context{1};
    // Who may connect to this server's CURVE sockets; made before them.
    transport::ZapHandler zap{context};
    // The agent plane's keys, from the join token: the server's own, and
    // the one every agent holds.
    transport::JoinKeys join;
    // What this server's task senders connect to render clients with.
    transport::CurveKeys task_keys = transport::make_curve_keys();
    // Per session, per agent id: the render client's keys, made for it.
    std::map<std::string, std::map<std::string, transport::CurveKeys>> render_keys;
    zmq::socket_t socket{context, zmq::socket_type::router};
    // The HTTP side's requests, over inproc: this process's own.
    zmq::socket_t operator_socket{context, zmq::socket_type::router};
    std::string operator_endpoint;
    // Where replies to the message being handled go: the socket it came on.
    zmq::socket_t* answering = &socket;
    std::string endpoint;
    Inventory inventory;
    // The one judge of bearer tokens; this loop is its only writer.
    std::shared_ptr<KeyTable> keys;

    // Output of the render clients: final images and frame reports; the
    // same from render clients on this host and user, without CURVE, when
    // this server could make its private folder.
    zmq::socket_t reports{context, zmq::socket_type::pull};
    std::string report_endpoint;
    std::optional<transport::LocalFolder> local_folder;
    zmq::socket_t local_reports{context, zmq::socket_type::pull};
    std::string local_report_endpoint;
    std::string local_host = transport::host_identity();

    std::map<std::string, Session> sessions;
    // The sessions that share their pipes, and whose frames go next.
    PipeTurns turns;
    bool taking_turns = false;
    // Per session, per agent id: the socket to its render client's inbox.
    std::map<std::string, std::map<std::string, zmq::socket_t>> task_sockets;

    StateStore store;
    std::map<std::string, StoredApplication> applications;  // by id
    ReservationBook reservations;
    // The time that reservations and deadlines are compared with.
    CalendarClock calendar;

    // Sessions accepted but not started: waiting for their pipes, oldest
    // first; and those of them that ended before they started.
    struct Queued {
        std::string id;
        SessionSetup setup;
    };
    std::deque<Queued> queue;
    std::map<std::string, v1::SessionInfo> never_started;
    TimePoint next_admission{};

    // Sessions whose camera moved since the last tick wrote them.
    std::set<std::string> camera_moved;

    // Finished frames, handed over as they are published, and those who
    // wait for them: the HTTP side's, whose threads wait there, never here.
    std::shared_ptr<FrameBroker> frames;

    // Why a session cannot start now, and with which refusal.
    struct NotAdmitted {
        v1::RefusalCode code;
        std::string reason;
    };

    // Closed and failed sessions stay listed, with their statistics and
    // error, until this many newer ones ended after them.
    static constexpr std::size_t finished_kept = 32;
    std::deque<std::string> finished;  // ids, oldest first

    // Replies go to `to` while this lives: the socket of the message
    // being handled.
    struct Answering {
        Impl& impl;
        zmq::socket_t* before;
        Answering(Impl& i, zmq::socket_t& to) : impl(i), before(i.answering) { i.answering = &to; }
        ~Answering() { impl.answering = before; }
        Answering(const Answering&) = delete;
        Answering& operator=(const Answering&) = delete;
    };

    // ---- the loop: what comes in, who sent it, what goes back (control_server.cpp) -------------
    explicit Impl(ControlServerOptions o);

    // The caller of a message from the HTTP side (which forwards the bearer
    // token) or the control network (no credential: the operator). Refuses
    // and returns nothing for a credential nobody has.
    std::optional<Caller> caller_of(const zmq::message_t& peer, const v1::AgentMessage& message);
    bool admin_only(const zmq::message_t& peer, const Caller& caller, const char* what);
    void send_to(const std::string& connection, const v1::AgentMessage& message);
    const Agent* agent_by_connection(const std::string& connection) const;
    const Agent* agent_by_name(const std::string& name) const;
    void reply(const zmq::message_t& peer, const v1::AgentMessage& message);

    void refuse(const zmq::message_t& peer, v1::RefusalCode code, const std::string& reason,
                const std::string& field = {});

    void handle(const zmq::message_t& peer, const std::string& sender,
                const v1::AgentMessage& message, TimePoint now);

    // One message of `from`: the agents' socket, whose senders ZAP named,
    // or the operator's, whose sender is this process's HTTP side.
    void receive_one(zmq::socket_t& from, TimePoint now);

    // ---- applications and reservations (control_accounts.cpp) ----------------------------------
    void create_application(const zmq::message_t& peer, const v1::CreateApplicationRequest& r);
    void list_applications(const zmq::message_t& peer);
    // The pipes of the alive agents, by name.
    std::set<PipeName> alive_pipes() const;

    // Per reservation, the pipes its started sessions hold, but for the
    // session `except`.
    std::map<std::string, std::size_t> pipes_in_use(const std::string& except = {}) const;
    v1::Reservation to_api(const ReservationEntry& entry, WallTime now) const;

    void create_reservation(const zmq::message_t& peer, const Caller& caller,
                            const v1::CreateReservationRequest& r);
    void list_reservations(const zmq::message_t& peer, const Caller& caller);

    void delete_reservation(const zmq::message_t& peer, const Caller& caller,
                            const std::string& id);
    void expire_reservations(WallTime now);
    // Every active reservation that keeps its pipes has them
    // (control_handover.cpp): the sessions ReservationBook::hand_overs
    // names are handed over, placed again where they may run, else ended.
    void hand_over_reservations(WallTime now);
    // Hands over the first session the rules name that `handed` lacks, on
    // one of the reservations `only` (empty: any), and adds it there;
    // false when there is none.
    bool hand_over_next(WallTime now, std::set<std::string>& handed,
                        const std::set<std::string>& only);
    void hand_over(Session& session, const ReservationEntry& reservation, WallTime now);
    // Takes back the pipes that `request`'s active reservations lend until
    // needed, a borrower at a time, until `admit` places it; returns what
    // the last try gave.
    std::variant<Placement, NotAdmitted> reclaim(const std::string& id,
                                                 const v1::OpenSession& request,
                                                 const core::Config& config, NotAdmitted refused);
    // Each session's `until`, when a reservation to come will need its
    // pipes (ReservationBook::deadlines), and the reservation it borrows
    // idle pipes of, as things stand now.
    void update_deadlines(WallTime now);
    // The started sessions' pipes, and the free pipes of the alive agents,
    // as the reservation book sees them.
    std::vector<Holding> holdings() const;
    std::set<PipeName> free_pipes() const;
    // The reservations taken back while a session of their application is
    // admitted (reclaim): they keep their idle pipes, and the borrowers
    // placed again meanwhile go elsewhere.
    std::set<std::string> reclaiming;

    // ---- sessions admitted, queued, started and ended (control_admission.cpp) ------------------

    // What the store kept: applications, reservations not yet ended, and
    // every session that had not ended, queued again to resume as soon as
    // its pipes are there (the agents that ran it before the restart
    // register again and stop their old render clients).
    void restore();
    void persist(const Queued& queued);
    void persist(const Session& session);

    // Holds pipes for `request`'s config that its application may use
    // now, for session `id`, leaving out what `except`'s started sessions
    // hold; or says why not. Throws std::out_of_range when it names a
    // reservation its application does not have.
    // Where `request`'s config would go now, the pipes of the sessions
    // `vacating` counted free; holds nothing.
    std::variant<Placement, NotAdmitted> fit(const v1::OpenSession& request,
                                             const core::Config& config, const std::string& except,
                                             const std::set<std::string>& vacating);
    std::variant<Placement, NotAdmitted> admit(const std::string& id,
                                               const v1::OpenSession& request,
                                               const core::Config& config,
                                               const std::string& except = {});
    // Places `setup` on pipes its application may use now and starts the
    // session `id`; or says why not. Throws std::out_of_range when it names
    // a reservation its application does not have.
    std::optional<NotAdmitted> start(const std::string& id, SessionSetup& setup);
    std::set<PipeName> pipe_names(const Placement& placement) const;
    // Starts the render clients of `session` where it was placed.
    void launch(Session& session);

    void open_session(const zmq::message_t& peer, const Caller& caller,
                      const v1::OpenSession& request);

    // Starts the queued sessions whose pipes are there now, oldest first;
    // a later one may start before an earlier one that needs more.
    void admit_queued();
    v1::SessionInfo queued_info(const Queued& queued) const;

    // A queued session closed or failed before it started.
    void end_unstarted(const Queued& queued, v1::SessionState state, const std::string& error);
    void forget_finished(const std::string& id);
    void close_session(const zmq::message_t& peer, const Caller& caller, const std::string& id);

    // Reservations that ended, queued sessions whose time came.
    void tick(TimePoint now);

    // A write the store could not make, refused so that the client may
    // retry once the disk has room: nothing of the request was kept.
    void refuse_unwritable(const zmq::message_t& peer, const std::string& what);
    void stop_session(Session& session, const std::string& reason);
    void finish_session(Session& session, const std::string& reason);
    void fail_session(Session& session, const std::string& reason);

    // A session that just failed: its render clients stop, its pipes are
    // freed, and whoever waits for its frames hears why.
    void session_failed(Session& session);
    void session_started(const std::string& connection, const v1::SessionStarted& started);

    // ---- sessions through a lost agent (control_recovery.cpp) ----------------------------------

    // Agents whose heartbeats stopped: each session on them is placed
    // again or failed, as its policy says.
    void agents_lost(const std::vector<Agent>& lost);
    // `session` lost `agent`: its render clients stop everywhere and start
    // again on free pipes its application may use (replace), or without
    // the agent's nodes (degrade, and replace without free pipes); where
    // neither can be, or under the fail policy, it fails saying `why`.
    void recover(Session& session, const Agent& agent, const std::string& why);
    // The render client of `session` on `agent` crashed; the agent lives
    // on. The session's policy applies as for a lost agent, up to
    // max_crashes crashes or hung frames in its last events: a fault that
    // comes back every time it starts fails it then.
    void render_client_crashed(Session& session, const Agent& agent, const std::string& why);
    static constexpr int max_crashes = 3;
    // Running sessions with a frame under way past the frame timeout: their
    // render clients start again (a hung one cannot be told from those
    // that wait for its frames), or, under the fail policy, they fail.
    void frames_overdue(TimePoint now);
    // A crash or hung frame of `session`'s render client, said in its
    // events already: its policy applies, unless it had max_crashes of
    // them, which fails it.
    void render_client_fault(Session& session, const std::string& agent_name,
                             const std::string& why, bool may_degrade);
    // What `session` does without the part of the agent named
    // `agent_name`, by its policy: placed again, degraded (where
    // `may_degrade`), one where the other cannot be, or failed.
    void apply_policy(Session& session, const std::string& agent_name, const std::string& why,
                      bool may_degrade);
    // Each of these either goes on with the session (true) or adds to
    // `refused` why it cannot.
    bool replace_session(Session& session, const std::string& agent_name, const std::string& why,
                         std::string& refused);
    bool degrade_session(Session& session, const std::string& agent_name, const std::string& why,
                         std::string& refused);
    // The same without `nodes` (said as `without`), the event naming
    // `agent_name` and, first, `cause` where there is one.
    bool degrade_session(Session& session, const std::set<std::string>& nodes,
                         const std::string& agent_name, const std::string& without,
                         const std::string& why, std::string& refused,
                         const std::string& cause = {});
    // admit() for a session that runs already, leaving out its own pipes.
    std::variant<Placement, NotAdmitted> admit_again(const Session& session,
                                                     const v1::OpenSession& request,
                                                     const core::Config& config);

    // ---- frames: cameras, tasks, reports, hand-over to the broker (control_frames.cpp) ---------

    // A camera that moves with every mouse event is written once a period,
    // not once an event.
    void persist_moved_cameras();

    void set_camera(const zmq::message_t& peer, const Caller& caller, const v1::SetCamera& request,
                    TimePoint now);

    // Sends frames while the session's latency window allows, or, when it
    // shares its pipes, while it is its turn.
    void pump(Session& session, TimePoint now);
    // The frames that time lets go: the stills of on-demand sessions whose
    // camera rested, the next frames of sessions a framerate equalizer paces.
    void send_due_frames(TimePoint now);
    // How long the loop may wait for a message: the poll period, or less
    // when a still or a paced frame is due sooner.
    std::chrono::milliseconds wait_before(TimePoint now) const;

    // False when the session failed at it.
    bool issue_frame(Session& session, TimePoint now);

    // Issues the frames of the sessions that share pipes, a turn at a time,
    // until none may go. A session failing meanwhile leaves the turns and
    // asks again; the loop here answers that.
    void take_turns(TimePoint now);

    // The frames `session` published since it last did, handed to the
    // broker: a pointer each, the pixels stay where they are.
    void hand_over(const Session& session);

    // The viewers' word on their pace, from the broker's feeds.
    void watches_told(TimePoint now);
    void bind_local_reports();
    void receive_report(zmq::socket_t& inbox);

    // ---- what a caller may see of sessions and pipes (control_listing.cpp) ---------------------

    // The session `id` as `caller` may see it; another application's is
    // not found, as one that does not exist.
    // An application sees which pipes are busy, never whose: a session id
    // of another application is its business alone.
    void hide_others(v1::StatusReply& status, const Caller& caller) const;

    // Sessions of `application` that hold or wait for pipes.
    std::size_t sessions_of(const std::string& application) const;
    Session* session_of(const zmq::message_t& peer, const Caller& caller, const std::string& id);
    Queued* queued_of(const Caller& caller, const std::string& id);

    // Every session `caller` sees, or only `only` (an id), in id order.
    void reply_sessions(const zmq::message_t& peer, const Caller& caller, const std::string& only,
                        bool with_history = false);
};

}  // namespace tessera::server
