// Internal helpers shared by rotor_spec.cpp and rotor_assembly.cpp (not a public header).
#pragma once

#include <string>

#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model::internal {

/// Standard gravity used for the vertical steady current (docs/rotors.md), m/s².
inline constexpr double kGravity = 9.81;

/// Number of FE nodes of a spec: the lumped elements, then each shaft segment adds `elements`
/// nodes (plus a start node when there are no lumped elements).
int NodeCount(const RotorSpec& spec);

/// Total rotor mass (lumped elements + distributed segments), kg.
double TotalMass(const RotorSpec& spec);

/// AMB linearisation (docs/rotors.md) for a rotor of mass `total_mass` (no validation).
BearingLinearisation LineariseBearings(const RotorSpec& spec, double total_mass);

/// Checks a spec built in code (the TOML parser checks the same rules with line numbers).
/// Throws std::invalid_argument "SOURCE: key 'K': rule".
void ValidateRotorSpec(const RotorSpec& spec);

}  // namespace gyrosyn::model::internal
