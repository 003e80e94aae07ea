#pragma once
/// The disk–beam contacts of the compliant coupling scheme (docs/coupling.md), solved together
/// against the FEM step's compliance: the beam answers the contact forces F, so contact c's
/// overlap is xi_c(F) = xi_free_c - sum_d g_cd F_d with g_cd = n_y,c n_y,d N_c^T G N_d, its
/// rate xi_dot_free_c - cv sum_d g_cd F_d (cv the FEM step's velocity factor), and the normal
/// forces satisfy F_c = Fn(xi_c(F), xi_dot_c(F)) for every contact.
#include <Eigen/Dense>
#include <vector>

#include "dem_node/beam_surface.hpp"
#include "dem_node/contact_models.hpp"

namespace gleb::dem {

/// A normal contact law: its force and stiffness at overlap xi (m) and approach rate xi_dot.
using NormalLawFn = NormalOut (*)(const PairConst&, const ModelConst&, double xi, double xi_dot);

/// One disk–beam contact against the FEM's free prediction (no contact force on the beam).
struct CompliantContact {
  const SurfacePoint* sp;  ///< the closest point on the beam: element, shape functions, normal
  double xi;               ///< overlap (m), > 0
  double xi_dot;           ///< approach rate (m/s)
  PairConst pc;            ///< the disk–beam law's constants
};

/// The solved contacts, in the order given.
struct CompliantSolution {
  std::vector<double> dxi;        ///< the overlap the beam's answer takes off, (g F)_c (m)
  std::vector<NormalOut> normal;  ///< the law at the solved overlap; fn is the solved force
};

class CompliantContactSolver {
 public:
  /// Solves F_c = Fn(xi_c(F), xi_dot_c(F)) for the contacts, G the compliance over the beam's
  /// full DOFs (2 per node: w, theta) and cv its velocity factor: the beam takes
  /// su (g F)_c off overlap c and cv (g F)_c off its rate, su = displacement_scale (1 for one
  /// DEM step per window; the multi-rate window's w(tau) (n-j+1)/n, docs/coupling.md). One
  /// contact: safeguarded Newton on [0, Fn(xi_free)] (the residual increases strictly with F),
  /// to a relative 1e-14; several: projected Newton with F >= 0, to |dF| <= 1e-12 |F|, and
  /// where that does not settle (contacts opening and closing, a law that jumps at zero
  /// overlap) nonlinear Gauss–Seidel with bracketed scalar solves (coordinate descent on a
  /// convex function, to a sweep that changes no force by 1e-13 of the largest); else
  /// std::runtime_error naming the time t and the number of contacts.
  /// `warm`: forces to start from (several contacts only); Newton is skipped and Gauss–Seidel
  /// starts there (BandedCompliantSolver's last iterate where it did not settle).
  static CompliantSolution Solve(const std::vector<CompliantContact>& contacts,
                                 const Eigen::MatrixXd& G, double velocity_factor, NormalLawFn law,
                                 const ModelConst& mc, double t, double displacement_scale = 1.0,
                                 const Eigen::VectorXd* warm = nullptr);
};

/// The same solve for many contacts in the beam's displacements y instead of the forces: the
/// beam answer y = G B^T F (B the contacts' rows n_y N over the element DOFs) satisfies
/// A y = B^T psi(B y) with A = G^-1 on the free DOFs, the gradient of the convex
/// y^T A y / 2 - sum_a int psi_a. Newton's matrix A + B^T S B (S the laws' slopes) is banded
/// like the FEM's own matrices (a contact couples the 4 DOFs of one element), so an iteration
/// costs O(N b^2) for N DOFs of bandwidth b, against O(m^3) for the dense m x m system of
/// CompliantContactSolver::Solve: 3 against 170 thousand flops for the 80 disks on the beam
/// of the 159-disk layer. A line search on the directional derivative (non-decreasing along
/// the step, the potential being convex) keeps it from cycling where contacts open and close.
class BandedCompliantSolver {
 public:
  /// From the compliance over the full DOFs. ok() is false (use CompliantContactSolver) when G
  /// is not symmetric positive definite on the DOFs it moves or its inverse is not banded
  /// (bandwidth > 8, entries beyond the band above 1e-10 of the diagonal), e.g. a modal beam.
  explicit BandedCompliantSolver(const Eigen::MatrixXd& G);
  ~BandedCompliantSolver();
  bool ok() const { return ok_; }
  int bandwidth() const { return band_; }
  /// The last solve's beam answer, where the next one starts (part of a checkpoint).
  Eigen::VectorXd& warm_start() { return y_; }
  const Eigen::VectorXd& warm_start() const { return y_; }
  /// As CompliantContactSolver::Solve for laws that clamp the force at zero (no attraction),
  /// starting from the last solve's beam answer, to a residual of 1e-13 of its terms (or its
  /// roundoff floor below 1e-10; docs/coupling.md, "Many contacts"); false when 30 Newton
  /// iterations do not settle (the caller then
  /// uses the dense solve, whose Gauss–Seidel handles a law that jumps at zero overlap: the
  /// 2D Hertz dashpot of a contact closing fast, where Newton stalls), with the last iterate's
  /// forces in `warm` when given.
  bool Solve(const std::vector<CompliantContact>& contacts, double velocity_factor, NormalLawFn law,
             const ModelConst& mc, double displacement_scale, CompliantSolution* out,
             Eigen::VectorXd* warm = nullptr);

 private:
  bool ok_ = false;
  int band_ = 0, nf_ = 0;
  std::vector<int> free_;  ///< full DOF -> free DOF index, -1 where G moves nothing
  std::vector<double> a_;  ///< A's lower band in the sparse matrix's value order
  double amax_ = 0;        ///< its largest entry
  Eigen::VectorXd y_;      ///< the last solve's beam answer, where the next one starts
  std::vector<int> col_;   ///< start of each column's values
  std::vector<double> h_;  ///< A + B^T S B in a_'s layout, then its Cholesky factor L
  /// The band Cholesky factorisation of h_ in place (false: not positive definite), and the
  /// solve with it. (Eigen's SimplicialLLT did the same with a permuted copy per
  /// factorisation: a third of the solve's time on the layer.)
  bool Factor();
  void Solve(const Eigen::VectorXd& r, Eigen::VectorXd* x) const;
  void MulA(const Eigen::VectorXd& x, Eigen::VectorXd* y) const;
};

}  // namespace gleb::dem
