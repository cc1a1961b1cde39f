#include "core/corotational_fem.h"
#include "core/sparse_cholesky.h"
#include "test_meshes.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

using namespace brainshift;

namespace {

Eigen::Matrix3d rotation(double angle_rad, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

Positions rotate(const Positions& x, const Eigen::Matrix3d& r) { return x * r.transpose(); }

// A smooth deformation of the rest shape with strain of order `amplitude`.
Positions deformed(const TetMesh& mesh, double amplitude) {
  Positions x = mesh.rest_positions_mm;
  for (int n = 0; n < mesh.node_count(); ++n) {
    const Eigen::Vector3d p = mesh.rest_positions_mm.row(n).transpose();
    x.row(n) += amplitude * Eigen::RowVector3d(std::sin(p.y()) + 0.3 * p.z(), 0.5 * p.x() * p.z(), std::cos(p.x()) * p.y());
  }
  return x;
}

Eigen::VectorXd forces(const CorotationalFem& fem, const Positions& x) {
  Eigen::VectorXd f;
  std::vector<Eigen::Matrix3d> r;
  fem.elastic_forces(x, f, r);
  return f;
}

// -df/dx by central differences of step h (mm): truncation O(h^2), round-off ~1e-16/h.
Eigen::MatrixXd finite_difference_stiffness(const CorotationalFem& fem, const Positions& x, double h) {
  Eigen::MatrixXd fd(fem.dof_count(), fem.dof_count());
  for (int d = 0; d < fem.dof_count(); ++d) {
    Positions xp = x, xm = x;
    xp(d / 3, d % 3) += h;
    xm(d / 3, d % 3) -= h;
    fd.col(d) = -(forces(fem, xp) - forces(fem, xm)) / (2 * h);
  }
  return fd;
}

}  // namespace

TEST_CASE("K0 is symmetric, positive semi-definite, with exactly 6 rigid-body zero modes", "[fem]") {
  const CorotationalFem fem(test::box(2, 1, 1, 2, 1, 1, {1.5e-3, 0.45}));
  const Eigen::MatrixXd k = Eigen::MatrixXd(fem.rest_stiffness());
  REQUIRE(k.norm() > 0);
  CHECK((k - k.transpose()).norm() <= 1e-14 * k.norm());
  const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(k).eigenvalues();
  const double tol = 1e-10 * eig.maxCoeff();  // round-off of a 36 x 36 matrix
  int zero = 0;
  for (int i = 0; i < eig.size(); ++i) {
    CHECK(eig[i] > -tol);
    zero += std::abs(eig[i]) < tol;
  }
  CHECK(zero == 6);
}

TEST_CASE("patch test: a linear displacement field is reproduced exactly by K0", "[fem]") {
  // Boundary nodes carry u = A x + b; the interior solved with K0 must carry the same
  // field (constant strain is in the element space), to round-off.
  const TetMesh mesh = test::box(3, 3, 3, 3, 3, 3, {1.5e-3, 0.45});
  const CorotationalFem fem(mesh);
  Eigen::Matrix3d a;
  a << 0.01, -0.02, 0.005, 0.03, 0.0, -0.01, 0.002, 0.01, -0.015;
  const Eigen::Vector3d b(0.1, -0.2, 0.3);
  std::vector<int> boundary;
  for (int n = 0; n < mesh.node_count(); ++n) {
    const auto p = mesh.rest_positions_mm.row(n);
    if (p.minCoeff() < 1e-9 || p.maxCoeff() > 3 - 1e-9) boundary.push_back(n);
  }
  REQUIRE(boundary.size() < static_cast<std::size_t>(mesh.node_count()));  // 8 interior nodes
  Eigen::VectorXd u_linear(3 * mesh.node_count());
  for (int n = 0; n < mesh.node_count(); ++n) {
    u_linear.segment<3>(3 * n) = a * mesh.rest_positions_mm.row(n).transpose() + b;
  }
  // K u = 0 on free DOFs with u prescribed on the boundary: K_ff u_f = -K_fb u_b.
  const Eigen::SparseMatrix<double> k = fem.rest_stiffness();
  Eigen::VectorXd u_boundary = Eigen::VectorXd::Zero(u_linear.size());
  for (int n : boundary) u_boundary.segment<3>(3 * n) = u_linear.segment<3>(3 * n);
  const SparseCholesky solver(k, boundary);
  const Eigen::VectorXd u = solver.solve(Eigen::VectorXd(-(k * u_boundary))) + u_boundary;
  CHECK((u - u_linear).cwiseAbs().maxCoeff() < 1e-10);
}

TEST_CASE("corotational tangent matches finite differences of the forces at stress-free states", "[fem]") {
  const TetMesh mesh = test::box(2, 1, 1, 2, 1, 1, {1.5e-3, 0.45});
  const CorotationalFem fem(mesh);
  const Eigen::Matrix3d r = rotation(0.7, Eigen::Vector3d(1, 2, 3));
  Positions x = rotate(mesh.rest_positions_mm, r);
  x.rowwise() += Eigen::RowVector3d(1, -2, 0.5);
  Eigen::VectorXd f0;
  std::vector<Eigen::Matrix3d> rotations;
  fem.elastic_forces(x, f0, rotations);
  const Eigen::MatrixXd k = Eigen::MatrixXd(fem.stiffness(rotations));
  const Eigen::MatrixXd fd = finite_difference_stiffness(fem, x, 1e-6);
  REQUIRE(k.norm() > 0);
  CHECK((fd - k).norm() <= 1e-6 * k.norm());
}

TEST_CASE("away from stress-free states the tangent error is proportional to the strain", "[fem]") {
  // K = sum R K_e R^T omits the derivative of R (as the paper does); the omitted term
  // is linear in the stress, so halving the strain halves the discrepancy.
  const TetMesh mesh = test::box(2, 1, 1, 2, 1, 1, {1.5e-3, 0.45});
  const CorotationalFem fem(mesh);
  auto discrepancy = [&](double amplitude) {
    const Positions x = deformed(mesh, amplitude);
    Eigen::VectorXd f0;
    std::vector<Eigen::Matrix3d> rotations;
    fem.elastic_forces(x, f0, rotations);
    const Eigen::MatrixXd k = Eigen::MatrixXd(fem.stiffness(rotations));
    return (finite_difference_stiffness(fem, x, 1e-7) - k).norm() / k.norm();
  };
  const double e1 = discrepancy(0.02), e2 = discrepancy(0.01);
  CAPTURE(e1, e2);
  REQUIRE(e1 > 1e-8);  // the omitted term is really there
  CHECK(e1 < 0.05);
  CHECK(e2 / e1 == Approx(0.5).margin(0.1));
}

TEST_CASE("rigid rotation: corotational forces rotate and do not swell, linear elasticity does", "[fem]") {
  const TetMesh mesh = test::box(2, 1, 1, 4, 2, 2, {1.5e-3, 0.45});
  const CorotationalFem fem(mesh);
  const Eigen::Matrix3d r = rotation(M_PI / 2, Eigen::Vector3d(0, 0, 1));
  SECTION("a pure rotation gives no force") {
    const Positions x = rotate(mesh.rest_positions_mm, r);
    const double scale = fem.element_stiffness(0).norm() * 2.0;  // force per mm of strain, N
    CHECK(forces(fem, x).cwiseAbs().maxCoeff() < 1e-12 * scale);
    // Linear elasticity reads a 90 degree rotation as a large strain ("swelling").
    CHECK(fem.linear_elastic_forces(x).cwiseAbs().maxCoeff() > 1e-2 * scale);
  }
  SECTION("rotating a deformed mesh rotates its forces") {
    const Positions x = deformed(mesh, 0.01);
    const Eigen::VectorXd f = forces(fem, x);
    const Eigen::VectorXd f_rotated = forces(fem, rotate(x, r));
    Eigen::VectorXd expected(f.size());
    for (int n = 0; n < mesh.node_count(); ++n) expected.segment<3>(3 * n) = r * f.segment<3>(3 * n);
    REQUIRE(f.norm() > 0);
    CHECK((f_rotated - expected).norm() <= 1e-10 * f.norm());
    const Eigen::VectorXd linear_rotated = fem.linear_elastic_forces(rotate(x, r));
    CHECK((linear_rotated - expected).norm() > 0.1 * f.norm());
  }
  SECTION("for small strains corotational and linear forces agree") {
    // Relative difference O(strain): 1e-5 strain gives ~1e-5.
    const Positions x = deformed(mesh, 1e-5);
    const Eigen::VectorXd f = forces(fem, x), f_linear = fem.linear_elastic_forces(x);
    REQUIRE(f.norm() > 0);
    CHECK((f - f_linear).norm() <= 1e-3 * f.norm());
  }
}

TEST_CASE("inverted and collapsed elements are reported, not turned into NaN", "[fem]") {
  const TetMesh mesh = test::box(1, 1, 1, 1, 1, 1, {1.5e-3, 0.45});
  const CorotationalFem fem(mesh);
  Positions x = mesh.rest_positions_mm;
  x.col(2) *= -1;  // mirror: every tet inverted
  Eigen::VectorXd f;
  std::vector<Eigen::Matrix3d> rotations;
  ElementStateReport report = fem.elastic_forces(x, f, rotations);
  CHECK(report.inverted_elements == mesh.tet_count());
  CHECK(report.finite);
  x.setZero();  // everything collapsed onto one point
  report = fem.elastic_forces(x, f, rotations);
  CHECK(report.degenerate_rotations == mesh.tet_count());
  CHECK(report.finite);
  CHECK(f.allFinite());
}

TEST_CASE("compression barrier: zero above J_min, the gradient of kappa V0 (J - J_min - J_min ln(J / J_min)) below", "[fem]") {
  const Material material{1.5e-3, 0.45};
  const TetMesh mesh = test::box(2, 2, 2, 1, 1, 1, material);
  const CorotationalFem fem(mesh);
  const double j_min = 0.9;
  Eigen::VectorXd f_plain, f_barrier;
  std::vector<Eigen::Matrix3d> rotations;
  // A mild compression (J = 0.95 everywhere): the barrier stays off.
  Positions x = mesh.rest_positions_mm;
  x.col(2) *= 0.95;
  fem.elastic_forces(x, f_plain, rotations);
  ElementStateReport report = fem.elastic_forces(x, f_barrier, rotations, j_min);
  CHECK(report.barrier_elements == 0);
  CHECK(report.min_volume_ratio == Approx(0.95));
  CHECK((f_barrier - f_plain).norm() == 0);

  // Crushed to J = 0.3 along z: every tet is under the barrier.
  x = mesh.rest_positions_mm;
  x.col(2) *= 0.3;
  fem.elastic_forces(x, f_plain, rotations);
  report = fem.elastic_forces(x, f_barrier, rotations, j_min);
  CHECK(report.barrier_elements == mesh.tet_count());
  CHECK(report.min_volume_ratio == Approx(0.3));
  CHECK(report.inverted_elements == 0);
  const Eigen::VectorXd f_b = f_barrier - f_plain;
  // The barrier force is -dPsi/dx: central differences of the energy.
  const double kappa = material.youngs_modulus_n_per_mm2 / (3 * (1 - 2 * material.poisson_ratio));
  const auto energy = [&](const Positions& y) {
    double e = 0;
    for (int t = 0; t < mesh.tet_count(); ++t) {
      const double v0 = mesh.signed_volume(t, mesh.rest_positions_mm);
      const double j = mesh.signed_volume(t, y) / v0;
      if (j < j_min) e += kappa * v0 * (j - j_min - j_min * std::log(j / j_min));
    }
    return e;
  };
  const double h = 1e-6;
  double worst = 0;
  for (int n = 0; n < mesh.node_count(); ++n) {
    for (int c = 0; c < 3; ++c) {
      Positions plus = x, minus = x;
      plus(n, c) += h;
      minus(n, c) -= h;
      const double fd = -(energy(plus) - energy(minus)) / (2 * h);
      worst = std::max(worst, std::abs(fd - f_b[3 * n + c]));
    }
  }
  CHECK(worst <= 1e-6 * f_b.cwiseAbs().maxCoeff());
  // It pushes the box open along z: the top nodes up, the bottom nodes down.
  for (int n = 0; n < mesh.node_count(); ++n) {
    if (mesh.rest_positions_mm(n, 2) > 1) CHECK(f_b[3 * n + 2] > 0);
    if (mesh.rest_positions_mm(n, 2) < 1) CHECK(f_b[3 * n + 2] < 0);
  }
  CHECK_THROWS_WITH(fem.elastic_forces(x, f_barrier, rotations, 1.0),
                    Catch::Contains("compression barrier volume ratio 1.000000 is outside [0, 1)"));
}

TEST_CASE("cantilever converges with refinement towards the Timoshenko tip deflection", "[fem]") {
  // Beam L = 10 mm, square section h = 1 mm, E = 1 N/mm^2, nu = 0.3 (linear tets lock
  // near 0.5), clamped at x = 0, tip load P = 1e-4 N along -z spread on the tip nodes.
  // Euler-Bernoulli: P L^3 / (3 E I) with I = h^4 / 12 -> 0.4 mm; Timoshenko adds
  // P L / (k G A), k = 5/6, G = E / 2.6 -> 0.4031 mm.
  const double length = 10, h = 1, load = 1e-4, e = 1.0, nu = 0.3;
  const double timoshenko = load * std::pow(length, 3) / (3 * e * std::pow(h, 4) / 12) +
                            load * length / (5.0 / 6.0 * e / (2 * (1 + nu)) * h * h);
  std::vector<double> deflection;
  for (int refine : {2, 4, 8}) {
    const TetMesh mesh = test::box(length, h, h, 10 * refine, refine, refine, {e, nu});
    const CorotationalFem fem(mesh);
    const std::vector<int> clamped = test::nodes_at(mesh, 0, 0.0);
    const std::vector<int> tip = test::nodes_at(mesh, 0, length);
    Eigen::VectorXd f = Eigen::VectorXd::Zero(fem.dof_count());
    for (int n : tip) f[3 * n + 2] = -load / tip.size();
    const Eigen::VectorXd u = SparseCholesky(fem.rest_stiffness(), clamped).solve(f);
    double mean = 0;
    for (int n : tip) mean -= u[3 * n + 2] / tip.size();
    deflection.push_back(mean);
  }
  CAPTURE(deflection[0], deflection[1], deflection[2], timoshenko);
  // Monotone convergence from below (locking makes coarse tets too stiff) ...
  CHECK(deflection[0] < deflection[1]);
  CHECK(deflection[1] < deflection[2]);
  CHECK(deflection[2] < timoshenko * 1.02);
  // ... with an error that falls faster than linearly (measured: x1.6 then x2.3 from
  // 1 to 2 to 4 elements through the thickness, tending to O(h^2)'s x4 as locking
  // fades), and the finest mesh (8 through the thickness) within 10% of the value.
  const double err1 = timoshenko - deflection[1], err2 = timoshenko - deflection[2];
  CHECK(err2 < err1 / 2.0);
  CHECK(std::abs(err2) < 0.10 * timoshenko);
}

TEST_CASE("lumped body forces add up to density times volume", "[fem]") {
  const TetMesh mesh = test::box(2, 3, 4, 2, 3, 4);
  const std::vector<Eigen::Vector3d> density(mesh.tet_count(), Eigen::Vector3d(0, 0, -1e-5));  // N/mm^3
  const Eigen::VectorXd f = lumped_body_forces(mesh, density);
  double fz = 0;
  for (int n = 0; n < mesh.node_count(); ++n) fz += f[3 * n + 2];
  CHECK(fz == Approx(-1e-5 * 24).epsilon(1e-12));
  CHECK_THROWS_WITH(lumped_body_forces(mesh, {}), Catch::Contains("body force"));
}
