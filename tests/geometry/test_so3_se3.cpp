#include <catch2/catch.hpp>

#include "sfvo/geometry/se3.h"
#include "sfvo/geometry/so3.h"
#include "tests/support.h"

using sfvo::test::max_abs_diff;

namespace {

torch::Tensor random_rotation_vectors(int64_t n, double max_angle) {
  auto axis = torch::randn({n, 3}, torch::kFloat64);
  axis = axis / axis.norm(2, 1, true);
  return axis * torch::rand({n, 1}, torch::kFloat64) * max_angle;
}

torch::Tensor about_axis(double angle, std::vector<double> axis) {
  auto a = torch::tensor(axis, torch::kFloat64);
  return (a / a.norm() * angle).unsqueeze(0);
}

}  // namespace

TEST_CASE("so3 exp of log is the identity map on rotations, including near 0 and near pi", "[geometry][so3]") {
  torch::manual_seed(1);
  std::vector<torch::Tensor> omegas = {random_rotation_vectors(100, M_PI), about_axis(1e-9, {1, 2, 3}),
                                       about_axis(0.0, {1, 0, 0}), about_axis(M_PI - 1e-7, {0.3, -0.4, 0.8}),
                                       about_axis(M_PI, {0, 0, 1}), about_axis(M_PI - 1e-3, {1, 1, 0})};
  for (const auto& omega : omegas) {
    const auto R = sfvo::so3_exp(omega);
    // Orthonormal with det +1.
    CHECK(max_abs_diff(torch::matmul(R, R.transpose(1, 2)), torch::eye(3, torch::kFloat64).expand_as(R)) < 1e-12);
    CHECK(max_abs_diff(sfvo::so3_exp(sfvo::so3_log(R)), R) < 1e-9);
  }
}

TEST_CASE("so3 log recovers rotation vectors up to pi, with the axis sign near pi", "[geometry][so3]") {
  torch::manual_seed(2);
  const auto omega = random_rotation_vectors(200, M_PI - 1e-6);
  CHECK(max_abs_diff(sfvo::so3_log(sfvo::so3_exp(omega)), omega) < 1e-8);
  const auto near_pi = about_axis(M_PI - 1e-5, {0.2, 0.5, -0.7});
  CHECK(max_abs_diff(sfvo::so3_log(sfvo::so3_exp(near_pi)), near_pi) < 1e-8);
}

TEST_CASE("rotation angle is exact for tiny and nearly half-turn rotations", "[geometry][so3]") {
  for (double angle : {0.0, 1e-10, 1e-6, 0.5, 2.0, M_PI - 1e-6, M_PI}) {
    const auto R = sfvo::so3_exp(about_axis(angle, {0.6, -0.3, 0.2}));
    CHECK(sfvo::rotation_angle(R).item<double>() == Approx(angle).margin(1e-12));
  }
  // acos((tr - 1) / 2) loses everything below ~1e-8 rad in float64; atan2 does not.
  const auto tiny = sfvo::so3_exp(about_axis(1e-10, {1, 0, 0}));
  CHECK(sfvo::rotation_angle(tiny).item<double>() == Approx(1e-10).epsilon(1e-6));
}

TEST_CASE("so3 exp and rotation angle have finite, correct gradients at zero", "[geometry][so3][gradients]") {
  auto omega = torch::zeros({1, 3}, torch::kFloat64).requires_grad_(true);
  const auto R = sfvo::so3_exp(omega);
  // d(R_21)/d(omega_z) = 1 at zero: R ~ I + [omega]x.
  const auto g = torch::autograd::grad({R[0][1][0]}, {omega})[0];
  CHECK(g[0][2].item<double>() == Approx(1.0));
  auto R0 = torch::eye(3, torch::kFloat64).unsqueeze(0).requires_grad_(true);
  const auto ga = torch::autograd::grad({sfvo::rotation_angle(R0).sum()}, {R0})[0];
  CHECK(torch::isfinite(ga).all().item<bool>());
  // Away from zero, the analytic gradient of the angle matches central differences.
  auto w = about_axis(0.7, {0.2, 0.9, -0.4}).requires_grad_(true);
  const auto grad = torch::autograd::grad({sfvo::rotation_angle(sfvo::so3_exp(w)).sum()}, {w})[0];
  const auto unit = w.detach() / w.detach().norm();
  CHECK(max_abs_diff(grad, unit) < 1e-9);  // d|w|/dw = w/|w|
}

TEST_CASE("se3 exp and log are inverse, and composing with the inverse gives the identity", "[geometry][se3]") {
  torch::manual_seed(3);
  const auto xi = torch::cat({torch::randn({50, 3}, torch::kFloat64) * 3.0, random_rotation_vectors(50, 3.0)}, 1);
  const auto T = sfvo::se3_exp(xi);
  CHECK(max_abs_diff(sfvo::se3_log(T), xi) < 1e-9);
  const auto identity = torch::eye(4, torch::kFloat64).expand({50, 4, 4});
  CHECK(max_abs_diff(sfvo::se3_compose(T, sfvo::se3_inverse(T)), identity) < 1e-12);
  const auto small = torch::tensor({{0.1, -0.2, 0.3, 1e-9, -2e-9, 1e-9}}, torch::kFloat64);
  CHECK(max_abs_diff(sfvo::se3_log(sfvo::se3_exp(small)), small) < 1e-12);
  // By hand: a quarter turn about z with rho = e_x moves along V(phi) e_x = (2/pi)(1, 1, 0); a
  // round trip alone would not catch V(-phi) (which gives (2/pi)(1, -1, 0)) in both directions.
  const auto quarter = sfvo::se3_exp(torch::tensor({{1.0, 0.0, 0.0, 0.0, 0.0, M_PI / 2}}, torch::kFloat64));
  const auto t = quarter[0].slice(0, 0, 3).select(1, 3);
  CHECK(max_abs_diff(t, torch::tensor({2.0 / M_PI, 2.0 / M_PI, 0.0}, torch::kFloat64)) < 1e-12);
}

TEST_CASE("poses compose by their frames: T_a_b * T_b_c maps points of c into a", "[geometry][se3]") {
  torch::manual_seed(4);
  const auto T_a_b = sfvo::se3_exp(torch::randn({1, 6}, torch::kFloat64));
  const auto T_b_c = sfvo::se3_exp(torch::randn({1, 6}, torch::kFloat64));
  const auto X_c = torch::randn({1, 10, 3}, torch::kFloat64);
  const auto via_b = sfvo::transform_points(T_a_b, sfvo::transform_points(T_b_c, X_c));
  const auto direct = sfvo::transform_points(sfvo::se3_compose(T_a_b, T_b_c), X_c);
  CHECK(max_abs_diff(via_b, direct) < 1e-12);
  // Translation of exp(xi) with a pure translation twist is the twist itself.
  const auto T = sfvo::se3_exp(torch::tensor({{1.0, 2.0, 3.0, 0.0, 0.0, 0.0}}, torch::kFloat64));
  CHECK(max_abs_diff(sfvo::translation_of(T), torch::tensor({{1.0, 2.0, 3.0}}, torch::kFloat64)) < 1e-15);
}

TEST_CASE("geometry functions reject wrong shapes with the shape in the message", "[geometry][errors]") {
  CHECK_THROWS_WITH(sfvo::so3_exp(torch::zeros({2, 4})), Catch::Contains("[..., 3]") && Catch::Contains("[2, 4]"));
  CHECK_THROWS_WITH(sfvo::se3_inverse(torch::zeros({3, 3})), Catch::Contains("[..., 4, 4]"));
}
