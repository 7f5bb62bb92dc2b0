#pragma once
// Bounded convex quadratic programs: the weights step of the weights solver.
#include <Eigen/Core>

namespace toonface {

/// \brief Minimises 1/2 x^T Q x + c^T x subject to lo <= x <= hi by a primal active-set method: Newton
/// steps on the free variables up to the first bound in the way, release of bound variables whose
/// gradient points into the box.
/// \pre Q symmetric positive definite (only its lower triangle is read), lo <= hi; \p x holds the start
/// (projected onto the box first) and receives the solution. Stops when no bound variable's diagonally scaled
/// gradient points inwards by more than \p tolerance. Returns the iterations used.
int solve_box_qp(const Eigen::MatrixXd& q, const Eigen::VectorXd& c, const Eigen::VectorXd& lo,
                 const Eigen::VectorXd& hi, Eigen::VectorXd& x, int max_iterations = 30,
                 double tolerance = 1e-6);

}  // namespace toonface
