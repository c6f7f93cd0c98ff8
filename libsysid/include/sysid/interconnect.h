// Interconnections of discrete-time SISO state-space models (same sample rate).
#ifndef SYSID_INTERCONNECT_H_
#define SYSID_INTERCONNECT_H_

#include "sysid/state_space.h"

namespace sysid {

/// Series connection u -> first -> second -> y: G = second * first. States: first's, then
/// second's. Throws std::invalid_argument when the sample rates differ.
StateSpace Series(const StateSpace& first, const StateSpace& second);

/// Parallel connection y = g1 u + g2 u. States: g1's, then g2's.
StateSpace Parallel(const StateSpace& g1, const StateSpace& g2);

/// k * G.
StateSpace Scale(const StateSpace& g, double k);

}  // namespace sysid

#endif  // SYSID_INTERCONNECT_H_
