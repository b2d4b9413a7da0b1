#pragma once
// Failure criteria as types: one struct per criterion, each in its own file pair under
// failure/criteria/ with its parse and its critical stretches side by side (docs/architecture.md,
// "Adding a failure criterion"). The config layer keeps a criterion's JSON block as written
// (config::CriterionBlock); parse_criterion reads it while the model is built.
#include <concepts>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "lpm/config/json_reader.hpp"
#include "lpm/config/specs.hpp"
#include "lpm/failure/criteria/energy.hpp"
#include "lpm/failure/criteria/ply_properties.hpp"
#include "lpm/failure/criteria/strength.hpp"
#include "lpm/failure/criteria/stretch.hpp"

namespace lpm::failure {

/// What every criterion provides: its config name, a strict parse of its block for a ply and for
/// the interface (config::JsonObject: unknown keys, missing or bad values name the JSON path), and
/// the critical stretch of a ply's bond family and of an interface bond (normal: along ±z).
template <class C>
concept FailureCriterionType = requires(const C c, config::JsonObject& block,
                                        const PlyProperties& ply, material::Family family,
                                        double radius) {
  { C::kName } -> std::convertible_to<const char*>;
  { C::parse_ply(block) } -> std::same_as<C>;
  { C::parse_interface(block) } -> std::same_as<C>;
  { c.ply_stretch(ply, family, radius) } -> std::same_as<double>;
  { c.interface_stretch(ply, ply, true, radius) } -> std::same_as<double>;
};

/// Every criterion a config may name, in the order error messages list them.
using Criterion = std::variant<StrengthCriterion, EnergyCriterion, StretchCriterion>;

/// Where a criterion block sits: in a material (the bonds within its plies) or in
/// laminate.interface (the bonds that join two plies).
enum class CriterionSite { ply, interface };

/// The names of the criteria ("strength", ...), in the variant's order.
std::vector<std::string> criterion_names();

/// The criterion of a block, or none for an absent one. Throws InputError naming the block's JSON
/// path when the criterion is unknown or missing, a key is unknown or a value is missing or not
/// positive (docs/config.md "Failure criteria").
std::optional<Criterion> parse_criterion(const config::CriterionBlock& block, CriterionSite site);

/// Critical stretch of the bonds of `family` (material frame) in a ply.
double ply_stretch(const Criterion& c, const PlyProperties& ply, material::Family family,
                   double radius);

/// Critical stretch of a bond joining plies i and j; `normal`: it is along ±z.
double interface_stretch(const Criterion& c, const PlyProperties& i, const PlyProperties& j,
                         bool normal, double radius);

}  // namespace lpm::failure
