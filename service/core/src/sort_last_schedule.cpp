#include "tessera/core/sort_last_schedule.hpp"

#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tessera::core {

namespace {

// IceT's BEGIN_PIVOT_FOR: low <= candidate < high, nearest `pivot` first,
// the one above before the one below at each distance.
std::optional<std::size_t> divisor_near(std::size_t n, std::size_t low, std::size_t pivot,
                                        std::size_t high) {
    const std::size_t span = pivot < (high + low) / 2 ? high - pivot : pivot - low + 1;
    for (std::size_t i = 1; i < 2 * span; ++i) {
        const std::size_t distance = i / 2;
        if (i % 2 == 0) {
            if (pivot < low + distance) continue;
            if (n % (pivot - distance) == 0) return pivot - distance;
        } else {
            if (high <= pivot + distance) continue;
            if (n % (pivot + distance) == 0) return pivot + distance;
        }
    }
    return std::nullopt;
}

// Radix-k rounds for the participants `active` (children, in data order),
// each round's group a run of `step` apart members: round i groups those
// whose indices differ in mixed-radix digit i only.
void radix_rounds(SortLastSchedule& schedule, const std::vector<std::size_t>& active,
                  const std::vector<std::size_t>& factors) {
    for (std::size_t v = 0; v < active.size(); ++v) {
        Participant& participant = schedule.participants[active[v]];
        Band band;
        std::size_t step = 1;
        for (const std::size_t k : factors) {
            const std::size_t digit = v / step % k;
            const std::size_t first = v - digit * step;
            Round round;
            for (std::size_t member = 0; member < k; ++member) {
                if (member == digit) continue;
                const std::size_t peer = active[first + member * step];
                round.sends.push_back({peer, band.part(member, k)});
                round.receives.push_back(peer);
            }
            band = band.part(digit, k);
            round.kept = band;
            step *= k;
            // The group of the next round's size: the runs of the group's
            // members, each with the child folded into it.
            const std::size_t last = active[v - v % step + step - 1];
            round.first_held = active[v - v % step];
            round.last_held = schedule.participants[last].fold_from.value_or(last);
            participant.rounds.push_back(std::move(round));
        }
        participant.tile = band;
    }
}

}  // namespace

const char* compositing_name(Compositing compositing) {
    switch (compositing) {
        case Compositing::direct_send:
            return "direct_send";
        case Compositing::binary_swap:
            return "binary_swap";
        case Compositing::radix_k:
            return "radix_k";
    }
    throw std::invalid_argument("compositing_name: no such schedule " +
                                std::to_string(static_cast<int>(compositing)));
}

std::optional<Compositing> compositing_named(std::string_view name) {
    for (const Compositing c : compositings) {
        if (name == compositing_name(c)) return c;
    }
    return std::nullopt;
}

Band Band::part(std::size_t index, std::size_t parts) const {
    const auto edge = [&](std::size_t from_top) {
        if (from_top == 0) return top;
        if (from_top == parts) return bottom;
        return top - (top - bottom) * static_cast<double>(from_top) / static_cast<double>(parts);
    };
    return {edge(index + 1), edge(index)};
}

std::vector<std::size_t> radix_k_factors(std::size_t participants, std::size_t k) {
    if (k < 2) throw std::invalid_argument("radix-k needs k >= 2, got " + std::to_string(k));
    std::vector<std::size_t> factors;
    for (std::size_t rest = participants; rest > 1;) {
        std::optional<std::size_t> factor;
        if (rest % k == 0) factor = k;
        if (!factor) factor = divisor_near(rest, 2, k, 2 * k);
        if (!factor) {
            // The smallest factor of a composite number is at most its
            // square root; above that, rest is prime.
            const auto root = static_cast<std::size_t>(std::sqrt(static_cast<double>(rest)));
            for (std::size_t candidate = 2 * k; candidate < root && !factor; ++candidate) {
                if (rest % candidate == 0) factor = candidate;
            }
        }
        factors.push_back(factor.value_or(rest));
        rest /= factors.back();
    }
    return factors;
}

SortLastSchedule sort_last_schedule(Compositing compositing, std::size_t participants,
                                    std::optional<std::size_t> k) {
    if (participants == 0) throw std::invalid_argument("a sort-last schedule needs participants");
    SortLastSchedule schedule;
    schedule.participants.resize(participants);
    std::vector<std::size_t> active;
    std::vector<std::size_t> factors;
    switch (compositing) {
        case Compositing::direct_send:
            for (std::size_t i = 0; i < participants; ++i) active.push_back(i);
            if (participants > 1) factors = {participants};
            break;
        case Compositing::binary_swap: {
            // Child 2i + 1 folds into child 2i for the first pairs, so every
            // group stays a run of consecutive children.
            const std::size_t rounds = std::bit_width(participants) - 1;
            const std::size_t folded = participants - (std::size_t{1} << rounds);
            for (std::size_t i = 0; i < folded; ++i) {
                schedule.participants[2 * i + 1].fold_to = 2 * i;
                schedule.participants[2 * i].fold_from = 2 * i + 1;
            }
            for (std::size_t i = 0; i < participants; ++i) {
                if (!schedule.participants[i].fold_to) active.push_back(i);
            }
            factors.assign(rounds, 2);
            break;
        }
        case Compositing::radix_k:
            for (std::size_t i = 0; i < participants; ++i) active.push_back(i);
            factors = radix_k_factors(participants, k.value_or(default_radix_k));
            break;
    }
    radix_rounds(schedule, active, factors);
    return schedule;
}

}  // namespace tessera::core
