#include "core/constraints.h"

namespace brainshift {

std::string to_string(ConstraintKind kind) {
  switch (kind) {
    case ConstraintKind::kDuraBilateral: return "omega_dura_bilateral";
    case ConstraintKind::kDuraUnilateral: return "psi_dura_unilateral";
    case ConstraintKind::kProbe: return "beta_probe_unilateral";
    case ConstraintKind::kVessel: return "phi_vessel_bounded";
  }
  return "unknown";
}

double ConstraintRow::dot(const Eigen::VectorXd& u) const {
  double s = 0;
  for (int a = 0; a < vertex_count; ++a) s += weights[a] * normal.dot(u.segment<3>(3 * vertices[a]));
  return s;
}

void ConstraintRow::add_force(double lambda_n, Eigen::VectorXd& f) const {
  for (int a = 0; a < vertex_count; ++a) f.segment<3>(3 * vertices[a]) += weights[a] * lambda_n * normal;
}

}  // namespace brainshift
