// Sessions that share pipes take turns at them: a frame of one such session
// is issued only while no other session has a frame under way on any of its
// pipes, and among the sessions that want a frame the one served longest
// ago goes first. So two sessions on one pipe alternate frame by frame, a
// continuous one does not starve an on-demand one, and a session alone on
// its pipes still keeps its config latency's frames in flight.
//
// Pure bookkeeping: the control loop says who wants a frame and who has one
// under way, and issues the frames this answers.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "tessera/server/reservation_book.hpp"

namespace tessera::server {

struct TurnState {
    bool wants = false;      // would issue a frame now if it were alone
    bool under_way = false;  // has a frame issued and not finished
};

class PipeTurns {
public:
    // `session` renders on `pipes` and lets other joined sessions use them
    // too. Throws std::invalid_argument when it joined already.
    void join(const std::string& session, std::set<PipeName> pipes);
    // Its frames take no more turns; its pipes are the others'.
    void leave(const std::string& session);
    bool has(const std::string& session) const { return members_.count(session) > 0; }
    std::vector<std::string> sessions() const;
    // The other joined sessions that share a pipe with `session`.
    std::set<std::string> sharing_with(const std::string& session) const;

    // Of the joined sessions (a state for each; a missing one neither wants
    // nor has a frame under way), those that may issue one frame now, in
    // turn order. A session that wants a frame but must wait holds its
    // pipes against every session after it in the order, so that it gets
    // them when they come free.
    std::vector<std::string> next(const std::map<std::string, TurnState>& states) const;
    // `session` issued a frame: it goes to the back of the order.
    void served(const std::string& session);

private:
    struct Member {
        std::set<PipeName> pipes;
        std::uint64_t served = 0;  // when it last issued a frame; 0: never
        std::uint64_t joined = 0;
    };
    std::map<std::string, Member> members_;
    std::uint64_t clock_ = 0;
};

}  // namespace tessera::server
