#pragma once
// What a failure criterion's critical stretch may read of one ply (failure/criterion.hpp).
#include "lpm/material/orthotropic.hpp"
#include "lpm/material/spring_constants.hpp"

namespace lpm::failure {

/// A ply's elastic constants (material frame) and its spring constants (which carry the lattice
/// radius: k ∝ R).
struct PlyProperties {
  material::EngineeringConstants constants;
  material::SpringConstants springs;
};

}  // namespace lpm::failure
