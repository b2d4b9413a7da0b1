#pragma once
// What the writers (snapshot, profiles, checkpoint) read of a built model: references to its
// parts, all of them types of the layers below output, never app::Model or the scene. The model
// assembly builds one (app::model_parts); the references stay valid while the model lives, and
// the bond states are read as they are when a writer runs.
#include <vector>

#include "lpm/bonds/bond_table.hpp"
#include "lpm/forces/forces.hpp"
#include "lpm/lattice/lattice.hpp"
#include "lpm/loading/boundary.hpp"

namespace lpm::output {

struct ModelParts {
  const lattice::Grid& grid;
  const lattice::ParticleStore& particles;
  const bonds::BondTable& bonds;  // including the current bond states
  const bonds::BondConstants& constants;
  const loading::Boundary& boundary;
  forces::LatticeView view;        // the force passes' view (bond-virial stress)
  double particle_volume = 0;      // 8R³
  std::vector<double> ply_angles;  // degrees per ply (failure::damage_group)
};

}  // namespace lpm::output
