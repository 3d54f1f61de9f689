#include <catch2/catch.hpp>

#include <limits>

#include "sfvo/geometry/so3.h"
#include "sfvo/solver/procrustes.h"
#include "sfvo/solver/synthetic_problem.h"
#include "tests/support.h"

TEST_CASE("procrustes returns the rotation that aligns weighted vector pairs", "[solver][procrustes]") {
  torch::manual_seed(41);
  const auto R_true = sfvo::random_rotations(16, 170.0, torch::kFloat64);
  const auto a = sfvo::normalized(torch::randn({16, 30, 3}, torch::kFloat64));
  const auto c = torch::bmm(a, R_true.transpose(1, 2));
  const auto H = torch::bmm(c.transpose(1, 2), a);
  const auto result = sfvo::procrustes_rotation(H);
  CHECK(sfvo::test::max_abs_diff(result.R, R_true) < 1e-12);
}

TEST_CASE("procrustes keeps det(R) = +1 for reflected input", "[solver][procrustes]") {
  const auto H = torch::diag(torch::tensor({3.0, 2.0, -1.0}, torch::kFloat64)).unsqueeze(0);
  const auto R = sfvo::procrustes_rotation(H).R;
  CHECK(torch::det(R).item<double>() == Approx(1.0));
  CHECK(sfvo::test::max_abs_diff(R, torch::eye(3, torch::kFloat64).unsqueeze(0)) < 1e-12);
}

TEST_CASE("procrustes gradient matches central differences, also with the reflection fix", "[solver][procrustes][gradients]") {
  torch::manual_seed(42);
  for (double last : {0.7, -0.7}) {
    auto H = (torch::diag(torch::tensor({3.0, 1.5, last}, torch::kFloat64)) + 0.2 * torch::randn({3, 3}, torch::kFloat64)).unsqueeze(0);
    H.requires_grad_(true);
    const auto G = torch::randn({1, 3, 3}, torch::kFloat64);
    const auto grad = torch::autograd::grad({(sfvo::procrustes_rotation(H).R * G).sum()}, {H})[0];
    const double h = 1e-6;
    for (int64_t i = 0; i < 9; ++i) {
      torch::NoGradGuard no_grad;
      auto plus = H.detach().clone();
      auto minus = H.detach().clone();
      plus.view(-1)[i] += h;
      minus.view(-1)[i] -= h;
      const double numeric =
          ((sfvo::procrustes_rotation(plus).R * G).sum().item<double>() - (sfvo::procrustes_rotation(minus).R * G).sum().item<double>()) / (2 * h);
      CHECK(grad.view(-1)[i].item<double>() == Approx(numeric).margin(1e-7));
    }
  }
}

TEST_CASE("procrustes of a non-finite H returns a finite rotation and zero singular values", "[solver][procrustes]") {
  auto H = torch::eye(3, torch::kFloat64).unsqueeze(0).repeat({2, 1, 1});
  H[1][0][1] = std::numeric_limits<double>::quiet_NaN();
  H[1][2][2] = std::numeric_limits<double>::infinity();
  const auto result = sfvo::procrustes_rotation(H);
  CHECK(torch::isfinite(result.R).all().item<bool>());
  CHECK(result.singular_values[1].abs().max().item<double>() == 0.0);
  CHECK(sfvo::test::max_abs_diff(result.R[0], torch::eye(3, torch::kFloat64)) < 1e-12);
}

TEST_CASE("the sync-free quaternion Wahba gives the SVD's rotation, singular values and gradient",
          "[solver][procrustes][quaternion]") {
  torch::manual_seed(17);
  const auto f64 = torch::TensorOptions().dtype(torch::kFloat64);
  // Random attitude profiles, some reflected (det < 0), some nearly rank 2, scales 1e-6 .. 1e6,
  // and profiles of real pose problems: a sum of w c a^T over nearly parallel bearing pairs.
  auto H = torch::randn({64, 3, 3}, f64);
  H.narrow(0, 0, 8).select(2, 2).neg_();
  H.narrow(0, 8, 8).select(2, 2).mul_(1e-5);
  H.narrow(0, 16, 8).mul_(1e-6);
  H.narrow(0, 24, 8).mul_(1e6);
  const auto spec = sfvo::SyntheticSpec{};
  const auto problem = sfvo::make_problem(spec).problem.forward;
  const auto H_pose = torch::bmm((problem.bearings * problem.rotation_weights.unsqueeze(-1)).transpose(1, 2),
                                 problem.points / problem.points.norm(2, -1, true));
  H = torch::cat({H, H_pose}, 0);
  const auto svd = sfvo::procrustes_rotation(H);
  const auto quaternion = sfvo::procrustes_rotation_quaternion(H);
  CHECK((quaternion.R - svd.R).abs().max().item<double>() < 1e-9);
  const auto relative_s = ((quaternion.singular_values - svd.singular_values).abs() /
                           svd.singular_values.select(1, 0).unsqueeze(1)).max().item<double>();
  CHECK(relative_s < 1e-7);
  CHECK(torch::allclose(torch::det(quaternion.R), torch::ones({H.size(0)}, f64), 0, 1e-12));
  // Zero and non-finite H: a finite rotation and zero singular values, as with the SVD.
  auto bad = torch::zeros({2, 3, 3}, f64);
  bad[1][0][0] = std::numeric_limits<double>::quiet_NaN();
  const auto degenerate = sfvo::procrustes_rotation_quaternion(bad);
  CHECK(torch::isfinite(degenerate.R).all().item<bool>());
  CHECK(degenerate.singular_values.abs().max().item<double>() == 0.0);
  // The backward pass is the SVD's.
  const auto Hg = H.narrow(0, 32, 8).clone().requires_grad_(true);
  const auto G = torch::randn({8, 3, 3}, f64);
  const auto g_svd = torch::autograd::grad({(sfvo::procrustes_rotation(Hg).R * G).sum()}, {Hg})[0];
  const auto g_quaternion = torch::autograd::grad({(sfvo::procrustes_rotation_quaternion(Hg).R * G).sum()}, {Hg})[0];
  CHECK((g_quaternion - g_svd).abs().max().item<double>() < 1e-9 * g_svd.abs().max().item<double>());
}
