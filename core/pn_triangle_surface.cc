#include "core/pn_triangle_surface.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace brainshift {
namespace {

enum { k300, k030, k003, k210, k120, k201, k021, k102, k012, k111 };

// Clamps (w2, w3) to the triangle domain w2, w3 >= 0, w2 + w3 <= 1.
Eigen::Vector2d clamp_to_triangle(Eigen::Vector2d s) {
  s = s.cwiseMax(0.0);
  const double sum = s.sum();
  if (sum > 1) s /= sum;
  return s;
}

}  // namespace

Positions vertex_normals(const SurfaceMesh& mesh) {
  Positions n = Positions::Zero(mesh.vertices_mm.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
    const Eigen::Vector3d a = mesh.vertices_mm.row(mesh.triangles(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.vertices_mm.row(mesh.triangles(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.vertices_mm.row(mesh.triangles(f, 2)).transpose();
    const Eigen::Vector3d area_normal = (b - a).cross(c - a);  // |.| = 2 * area
    for (int k = 0; k < 3; ++k) n.row(mesh.triangles(f, k)) += area_normal.transpose();
  }
  for (Eigen::Index v = 0; v < n.rows(); ++v) {
    const double len = n.row(v).norm();
    if (len > 0) n.row(v) /= len;
  }
  return n;
}

PnTriangleSurface::PnTriangleSurface(const SurfaceMesh& mesh)
    : mesh_(mesh), flat_index_(mesh.vertices_mm, mesh.triangles) {
  mesh_.validate();
  const Positions normals = vertex_normals(mesh_);
  patches_.resize(mesh_.triangles.rows());
  flat_normals_.resize(mesh_.triangles.rows());
  for (Eigen::Index f = 0; f < mesh_.triangles.rows(); ++f) {
    Eigen::Vector3d p[3], n[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = mesh_.vertices_mm.row(mesh_.triangles(f, k)).transpose();
      n[k] = normals.row(mesh_.triangles(f, k)).transpose();
    }
    // Edge control point near p_i towards p_j: (2 p_i + p_j - w_ij n_i) / 3 with
    // w_ij = (p_j - p_i) . n_i (Vlachos 2001).
    auto edge = [&](int i, int j) { return (2 * p[i] + p[j] - (p[j] - p[i]).dot(n[i]) * n[i]) / 3.0; };
    Patch& b = patches_[f];
    b[k300] = p[0], b[k030] = p[1], b[k003] = p[2];
    b[k210] = edge(0, 1), b[k120] = edge(1, 0);
    b[k021] = edge(1, 2), b[k012] = edge(2, 1);
    b[k102] = edge(2, 0), b[k201] = edge(0, 2);
    const Eigen::Vector3d e = (b[k210] + b[k120] + b[k021] + b[k012] + b[k102] + b[k201]) / 6.0;
    const Eigen::Vector3d v = (p[0] + p[1] + p[2]) / 3.0;
    b[k111] = e + (e - v) / 2.0;
    flat_normals_[f] = triangle_normal(mesh_.triangles, static_cast<int>(f), mesh_.vertices_mm);
    // A Bezier patch lies in the convex hull of its control points, so no patch point
    // is farther from its flat triangle than its farthest control point.
    for (const auto& c : b) {
      const Eigen::Vector3d w = closest_triangle_barycentric(c, p[0], p[1], p[2]);
      max_bulge_mm_ = std::max(max_bulge_mm_, (c - (w[0] * p[0] + w[1] * p[1] + w[2] * p[2])).norm());
    }
  }
}

Eigen::Vector3d PnTriangleSurface::evaluate(int f, const Eigen::Vector3d& w) const {
  const Patch& b = patches_[f];
  const double w1 = w[0], w2 = w[1], w3 = w[2];
  return b[k300] * w1 * w1 * w1 + b[k030] * w2 * w2 * w2 + b[k003] * w3 * w3 * w3 +
         3 * (b[k210] * w1 * w1 * w2 + b[k120] * w1 * w2 * w2 + b[k201] * w1 * w1 * w3 +
              b[k021] * w2 * w2 * w3 + b[k102] * w1 * w3 * w3 + b[k012] * w2 * w3 * w3) +
         6 * b[k111] * w1 * w2 * w3;
}

void PnTriangleSurface::partials(int f, const Eigen::Vector3d& w, Eigen::Vector3d* du, Eigen::Vector3d* dv) const {
  const Patch& b = patches_[f];
  const double w1 = w[0], w2 = w[1], w3 = w[2];
  const Eigen::Vector3d d1 = 3 * b[k300] * w1 * w1 + 6 * b[k210] * w1 * w2 + 3 * b[k120] * w2 * w2 +
                             6 * b[k201] * w1 * w3 + 3 * b[k102] * w3 * w3 + 6 * b[k111] * w2 * w3;
  const Eigen::Vector3d d2 = 3 * b[k030] * w2 * w2 + 3 * b[k210] * w1 * w1 + 6 * b[k120] * w1 * w2 +
                             6 * b[k021] * w2 * w3 + 3 * b[k012] * w3 * w3 + 6 * b[k111] * w1 * w3;
  const Eigen::Vector3d d3 = 3 * b[k003] * w3 * w3 + 3 * b[k201] * w1 * w1 + 3 * b[k021] * w2 * w2 +
                             6 * b[k102] * w1 * w3 + 6 * b[k012] * w2 * w3 + 6 * b[k111] * w1 * w2;
  // Parameters (u, v) = (w2, w3) with w1 = 1 - u - v.
  *du = d2 - d1;
  *dv = d3 - d1;
}

Eigen::Vector3d PnTriangleSurface::normal(int f, const Eigen::Vector3d& w) const {
  Eigen::Vector3d du, dv;
  partials(f, w, &du, &dv);
  Eigen::Vector3d n = du.cross(dv);
  const double len = n.norm();
  if (!(len > 0)) return flat_normals_[f];
  n /= len;
  return n.dot(flat_normals_[f]) < 0 ? Eigen::Vector3d(-n) : n;
}

SurfaceProjection PnTriangleSurface::project_on_patch(int f, const Eigen::Vector3d& q,
                                                      const Eigen::Vector3d& start) const {
  Eigen::Vector2d s(start[1], start[2]);
  constexpr int kGaussNewtonIterations = 8;
  for (int it = 0; it < kGaussNewtonIterations; ++it) {
    const Eigen::Vector3d w(1 - s.sum(), s[0], s[1]);
    Eigen::Vector3d du, dv;
    partials(f, w, &du, &dv);
    Eigen::Matrix<double, 3, 2> jac;
    jac << du, dv;
    const Eigen::Vector3d r = evaluate(f, w) - q;
    const Eigen::Matrix2d jtj = jac.transpose() * jac;
    if (std::abs(jtj.determinant()) < 1e-18) break;
    const Eigen::Vector2d next = clamp_to_triangle(s - jtj.inverse() * (jac.transpose() * r));
    const bool done = (next - s).norm() < 1e-9;
    s = next;
    if (done) break;
  }
  const Eigen::Vector3d w(1 - s.sum(), s[0], s[1]);
  SurfaceProjection out;
  out.point = evaluate(f, w);
  out.outward_normal = normal(f, w);
  out.triangle = f;
  out.distance_mm = (q - out.point).norm();
  return out;
}

SurfaceProjection PnTriangleSurface::project(const Eigen::Vector3d& q) const {
  SurfaceProjection best;
  if (flat_index_.empty()) return best;
  const TriangleHit flat = flat_index_.closest(q);
  best = project_on_patch(flat.triangle, q, flat.barycentric);
  // Another patch can be closer only if its flat triangle is within d + max bulge.
  for (const TriangleHit& h : flat_index_.within(q, best.distance_mm + max_bulge_mm_)) {
    if (h.triangle == flat.triangle) continue;
    const SurfaceProjection candidate = project_on_patch(h.triangle, q, h.barycentric);
    if (candidate.distance_mm < best.distance_mm) best = candidate;
  }
  return best;
}

}  // namespace brainshift
