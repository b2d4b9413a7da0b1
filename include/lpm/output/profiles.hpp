#pragma once
// Displacement and stress along lattice lines and planes (output.profiles, docs/config.md):
// profiles/<name>.csv with columns x,y,z,ux,uy,uz,sxx,syy,szz,syz,sxz,sxy,ply, one row per
// particle (reference position, displacement, bond-virial stress of docs/theory.md §7, ply index).
#include <cstdint>
#include <filesystem>
#include <vector>

#include "lpm/config/specs.hpp"
#include "lpm/output/model_parts.hpp"

namespace lpm::output {

/// The particles of one profile, in output order: a line is the lattice column nearest to
/// `at` (ties go to the column with the smaller coordinates), sorted along its axis; a plane is
/// the lattice plane nearest to `at[0]`, sorted by the other two axes (the first slower).
/// Empty only if the specimen has no particle at all.
std::vector<std::int32_t> select_profile(const config::ProfileSpec& spec, const ModelParts& model);

/// The CSV text of every profile in `specs` (output.profiles) for the displacement `u` (3 per
/// particle). Bond-virial stress from the shell sums of `u` (recomputed here).
std::vector<std::pair<std::string, std::string>> format_profiles(
    const std::vector<config::ProfileSpec>& specs, const ModelParts& model,
    const std::vector<double>& u);

/// Write profiles/<name>.csv under `directory` for every profile in `specs` (atomically, each
/// file). Returns the number of files written. Throws RunError if a file cannot be written.
int write_profiles(const std::filesystem::path& directory,
                   const std::vector<config::ProfileSpec>& specs, const ModelParts& model,
                   const std::vector<double>& u);

}  // namespace lpm::output
