#include <doctest/doctest.h>

#include "lpm/core/error.hpp"
#include "lpm/material/orthotropic.hpp"
#include "lpm/material/spring_constants.hpp"

using namespace lpm::material;

TEST_CASE("C is the inverse of the compliance and reproduces engineering constants") {
  EngineeringConstants c{171420, 9080, 9000, 5290, 5100, 3500, 0.32, 0.31, 0.30};
  const Stiffness C = stiffness_matrix(c);
  const Stiffness S = C.inverse();
  CHECK(1.0 / S(0, 0) == doctest::Approx(c.E1));
  CHECK(1.0 / S(2, 2) == doctest::Approx(c.E3));
  CHECK(-S(0, 1) / S(0, 0) == doctest::Approx(c.nu12));
  CHECK(-S(1, 2) / S(1, 1) == doctest::Approx(c.nu23));
  CHECK(1.0 / S(3, 3) == doctest::Approx(c.G23));
  CHECK(1.0 / S(5, 5) == doctest::Approx(c.G12));
  CHECK((C - C.transpose()).norm() < 1e-9 * C.norm());
}

TEST_CASE("non-positive-definite materials are refused, naming the failing condition") {
  auto message = [](EngineeringConstants c) {
    try {
      stiffness_matrix(c, "materials.bad");
    } catch (const lpm::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message({1, 1, 1, 0.4, 0.4, 0.4, 1.1, 0.1, 0.1}).find("1 - nu12*nu21 =") !=
        std::string::npos);
  CHECK(message({1, 1, 1, 0.4, 0.4, 0.4, 0.9, 0.4, 0.4}).find("2*nu21*nu32*nu13") !=
        std::string::npos);
  CHECK(message({1, 1, 1, 0.4, 0.4, 0.4, 0.49, 0.49, 0.49}).find("2*nu21*nu32*nu13") ==
        std::string::npos);
  CHECK(message({1, 1, 1, 0.4, 0.4, 0.4, 0.6, 0.6, 0.6}).find("nu23*nu32 - 2*nu21*nu32*nu13") !=
        std::string::npos);
  CHECK(message({1, -1, 1, 0.4, 0.4, 0.4, 0.3, 0.3, 0.3}).find("E2") != std::string::npos);
  CHECK(message({1, 1, 1, 0.4, 0.0, 0.4, 0.3, 0.3, 0.3}).find("G13") != std::string::npos);
  CHECK(message({1, 1, 1, 0.4, 0.4, 0.4, 0.3, 0.3, 0.3}).empty());
}

TEST_CASE("a material that satisfies the Cauchy relations has no nonlocal springs") {
  // Isotropic with nu = 1/4 satisfies C12 = C44 (docs/theory.md §3: then the model is a plain spring
  // network).
  const auto s = spring_constants(stiffness_matrix(EngineeringConstants::isotropic(200e9, 0.25)),
                                  1e-3, Closure::tensor);
  for (double t : s.T) CHECK(std::abs(t) < 1e-12 * s.k[0]);
  for (double k : s.k) CHECK(k > 0);
  // ... and for nu != 1/4 the nonlocal springs are needed.
  const auto s2 = spring_constants(stiffness_matrix(EngineeringConstants::isotropic(200e9, 0.3)),
                                   1e-3, Closure::tensor);
  CHECK(std::abs(s2.T[0]) > 1e-3 * s2.k[0]);
}

TEST_CASE("the tensor closure keeps transverse isotropy, the cyclic one does not") {
  EngineeringConstants c{171420, 9080, 9080, 5290, 5290, 3500, 0.32, 0.32, 0.30};
  const auto C = stiffness_matrix(c);
  const auto t = spring_constants(C, 0.5, Closure::tensor);
  CHECK(t.T[1] == doctest::Approx(t.T[2]));  // T3 = T5 (directions 2 and 3 equivalent)
  CHECK(t.T[3] == doctest::Approx(t.T[4]));  // T7 = T11
  const auto y = spring_constants(C, 0.5, Closure::cyclic);
  CHECK(y.T[0] == doctest::Approx(y.T[3]));  // cyclic: T1 = T7
  CHECK(std::abs(y.T[3] - y.T[4]) > 1e-6 * std::abs(y.T[3]));
  // The local springs do not depend on the closure.
  for (int f = 0; f < 6; ++f) CHECK(t.k[f] == y.k[f]);
}

TEST_CASE("stability: G23 just above G12/2 passes, just below is refused with the reason") {
  const double G12 = 5290;
  // Transversely isotropic: k3 = 4R(C22 − C23 − G12) and C22 − C23 = 2 G23.
  EngineeringConstants above{171420, 9080, 9080, G12, G12, 0.505 * G12, 0.32, 0.32, 0.0};
  above.nu23 = 9080 / (2 * above.G23) - 1;
  CHECK(stability_violation(spring_constants(stiffness_matrix(above), 0.5, Closure::tensor), above)
            .empty());
  EngineeringConstants below = above;
  below.G23 = 0.495 * G12;
  below.nu23 = 9080 / (2 * below.G23) - 1;
  const auto why =
      stability_violation(spring_constants(stiffness_matrix(below), 0.5, Closure::tensor), below);
  CHECK(why.find("k3") != std::string::npos);
  CHECK(why.find("G23 > G12/2") != std::string::npos);
  CHECK(stability_margin(spring_constants(stiffness_matrix(above), 0.5, Closure::tensor)) > 0);
}

TEST_CASE("rotating C by 90 degrees swaps the in-plane axes") {
  EngineeringConstants c{171420, 9080, 9000, 5290, 5100, 3500, 0.32, 0.31, 0.30};
  const auto C = stiffness_matrix(c);
  const auto R = rotate_about_z(C, 90);
  CHECK(R(0, 0) == doctest::Approx(C(1, 1)));
  CHECK(R(1, 1) == doctest::Approx(C(0, 0)));
  CHECK(R(0, 2) == doctest::Approx(C(1, 2)));
  CHECK(R(3, 3) == doctest::Approx(C(4, 4)));
  CHECK(R(5, 5) == doctest::Approx(C(5, 5)));
  const auto R360 = rotate_about_z(C, 360);
  CHECK((R360 - C).norm() < 1e-9 * C.norm());
}
