#include "lpm/failure/criterion.hpp"

#include <utility>

namespace lpm::failure {

namespace {

template <std::size_t... I>
std::vector<std::string> names(std::index_sequence<I...>) {
  return {std::variant_alternative_t<I, Criterion>::kName...};
}

// The alternative named `kind`, parsed from `block` (kind is one of criterion_names()).
template <std::size_t I = 0>
Criterion parse_named(const std::string& kind, config::JsonObject& block, CriterionSite site) {
  using C = std::variant_alternative_t<I, Criterion>;
  static_assert(FailureCriterionType<C>, "a failure criterion must provide what the concept lists");
  if constexpr (I + 1 < std::variant_size_v<Criterion>) {
    if (kind != C::kName) return parse_named<I + 1>(kind, block, site);
  }
  return site == CriterionSite::ply ? C::parse_ply(block) : C::parse_interface(block);
}

}  // namespace

std::vector<std::string> criterion_names() {
  return names(std::make_index_sequence<std::variant_size_v<Criterion>>{});
}

std::optional<Criterion> parse_criterion(const config::CriterionBlock& b, CriterionSite site) {
  if (!b.given()) return std::nullopt;
  // No file name: the model builder's caller names the config file (as for its other messages).
  config::JsonObject f(b.value, b.path, "");
  const std::vector<std::string> known = criterion_names();
  const std::string kind = f.choice("criterion", known, "");
  if (kind.empty()) {
    std::string list;  // "a", "b" or "c"
    for (std::size_t k = 0; k < known.size(); ++k)
      list += (k == 0 ? "" : (k + 1 == known.size() ? " or " : ", ")) + ("\"" + known[k] + "\"");
    f.fail("criterion", list);
  }
  Criterion c = parse_named(kind, f, site);
  f.finish();
  return c;
}

double ply_stretch(const Criterion& c, const PlyProperties& ply, material::Family family,
                   double radius) {
  return std::visit([&](const auto& k) { return k.ply_stretch(ply, family, radius); }, c);
}

double interface_stretch(const Criterion& c, const PlyProperties& i, const PlyProperties& j,
                         bool normal, double radius) {
  return std::visit([&](const auto& k) { return k.interface_stretch(i, j, normal, radius); }, c);
}

}  // namespace lpm::failure
