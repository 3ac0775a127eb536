// What a pipe's backend really offers: the GL version and renderer of a
// context made the way the render worker makes them (tessera_render).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "tessera/agent/agent.hpp"

namespace tessera::agent {

// Fills `offer`'s gl_version and gl_renderer from a small context of its
// backend. Where no context can be made, or the backend is an on-screen
// window (probing would open one), leaves them empty and returns why.
std::optional<std::string> probe(PipeOffer& offer);

// Probes the first offer and gives the others of the same backend its
// answer: the pipes of one host share a driver.
std::optional<std::string> probe(std::vector<PipeOffer>& offers);

}  // namespace tessera::agent
