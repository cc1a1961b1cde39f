// Force bound of one constraint row in physical units (issue 12 for the probe rows, issue 14
// for the vessel rows).
//
// A row stands for the patch of surface around its point, one row per spacing h (mm) of
// the decimated data: a disk of the same area, radius a = h / sqrt(pi). Pressing a rigid
// flat disk of radius a into an elastic half-space by a depth d takes the force
// (Boussinesq; Johnson, Contact Mechanics, eq. 3.35)
//     F = 2 a E* d,   E* = E / (1 - nu^2)                                  (N)
// with E in N/mm^2. The bound is that force at the largest local indentation d_max (mm)
// one row may impose on its own: a row can still follow a uniform shift of the whole
// footprint of any size (its neighbours carry the load with it), but a single row
// cannot dent the surface by more than d_max against the surface around it.
//   E = 1.5e-3 N/mm^2, nu = 0.45, h = 5 mm, d_max = 2 mm: F = 2.12e-2 N.
// Probe rows (beta): h = the footprint decimation step, d_max = constraints.probe_max_indentation_mm.
//
// A vessel row (Phi, eq. 25) pulls a point inside the brain, with tissue on every side, not
// a surface. Its patch is a rigid sphere of the same radius a = h / sqrt(pi) (its great
// circle has the disk's area) embedded in an infinite elastic solid; translating it by d
// takes the force (the classical result for a rigid spherical inclusion, built on Kelvin's
// point-force solution; in the incompressible limit it is Stokes' drag 6 pi mu a d)
//     F = 24 pi mu a d (1 - nu) / (5 - 6 nu),   mu = E / (2 (1 + nu))          (N)
// 2.5 times the punch's force at nu = 0.45. When constraints.max_vessel_force_n = 0: h = the
// vessel decimation step, d_max = the outlier distance d_t of eq. 24 (a pairing farther than
// d_t is rejected, so no row should pull its point by more than d_t on its own): h = 2.5 mm,
// d_t = 1.5 mm give F = 1.97e-2 N, twenty times the paper's 1e-3 N (a number in SOFA's
// units for their model, DESIGN.md section 10).
#pragma once

namespace brainshift {

// 2 a E / (1 - nu^2) d_max with a = spacing_mm / sqrt(pi). Throws std::invalid_argument
// naming the value when E <= 0, nu outside (-1, 0.5), spacing or depth <= 0.
double contact_force_bound_n(double youngs_modulus_n_per_mm2, double poisson_ratio, double spacing_mm,
                             double max_indentation_mm);

// 24 pi mu a d_max (1 - nu) / (5 - 6 nu) with a = spacing_mm / sqrt(pi); refuses as above.
double inclusion_force_bound_n(double youngs_modulus_n_per_mm2, double poisson_ratio, double spacing_mm,
                               double max_displacement_mm);

}  // namespace brainshift
