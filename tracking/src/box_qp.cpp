#include "box_qp.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace toonface {

int solve_box_qp(const Eigen::MatrixXd& q, const Eigen::VectorXd& c, const Eigen::VectorXd& lo,
                 const Eigen::VectorXd& hi, Eigen::VectorXd& x, int max_iterations, double tolerance) {
  // Primal active-set method: Newton on the free variables, a ratio test that stops at the first
  // bound in the way (that variable joins the fixed set), and release of fixed variables whose
  // gradient points into the box once the free-set minimum is reached.
  const int n = static_cast<int>(c.size());
  auto qat = [&q](int i, int j) { return i >= j ? q(i, j) : q(j, i); };  // lower triangle only
  x = x.cwiseMax(lo).cwiseMin(hi);
  Eigen::VectorXd g = q.selfadjointView<Eigen::Lower>() * x + c;
  // fixed[i]: -1 at lo, +1 at hi, 0 free. Start with the bounds that the gradient pushes against.
  std::vector<int> fixed(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    if (x[i] <= lo[i] && g[i] >= 0) fixed[static_cast<std::size_t>(i)] = -1;
    if (x[i] >= hi[i] && g[i] <= 0) fixed[static_cast<std::size_t>(i)] = +1;
  }
  std::vector<int> free;
  free.reserve(static_cast<std::size_t>(n));
  Eigen::MatrixXd qf;
  Eigen::VectorXd gf, d;
  int it = 0;
  for (; it < max_iterations; ++it) {
    free.clear();
    for (int i = 0; i < n; ++i)
      if (fixed[static_cast<std::size_t>(i)] == 0) free.push_back(i);
    const int m = static_cast<int>(free.size());
    double t = 1.0;
    int blocking = -1;
    if (m > 0) {
      qf.resize(m, m);
      gf.resize(m);
      for (int a = 0; a < m; ++a) {
        const int i = free[static_cast<std::size_t>(a)];
        gf[a] = g[i];
        for (int b = 0; b <= a; ++b) qf(a, b) = qat(i, free[static_cast<std::size_t>(b)]);
      }
      Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt(qf);
      if (llt.info() != Eigen::Success) {
        qf.diagonal().array() += 1e-9 * (1.0 + qf.diagonal().cwiseAbs().maxCoeff());
        llt.compute(qf);
      }
      d = -llt.solve(gf);
      for (int a = 0; a < m; ++a) {
        const int i = free[static_cast<std::size_t>(a)];
        const double room =
            d[a] < 0 ? x[i] - lo[i] : (d[a] > 0 ? hi[i] - x[i] : std::numeric_limits<double>::infinity());
        const double ta = room / std::abs(d[a]);
        if (ta < t) {
          t = ta;
          blocking = a;
        }
      }
      for (int a = 0; a < m; ++a) {
        const int i = free[static_cast<std::size_t>(a)];
        const double step = t * d[a];
        if (step == 0.0) continue;
        x[i] = std::clamp(x[i] + step, lo[i], hi[i]);
        for (int r = 0; r < n; ++r) g[r] += qat(r, i) * step;
      }
    }
    if (blocking >= 0) {
      const int i = free[static_cast<std::size_t>(blocking)];
      const bool to_lo = d[blocking] < 0;
      x[i] = to_lo ? lo[i] : hi[i];
      fixed[static_cast<std::size_t>(i)] = to_lo ? -1 : +1;
      continue;
    }
    // At the minimum over the free set: release every fixed variable whose gradient points inwards
    // by more than the tolerance (in diagonally scaled units).
    bool released = false;
    for (int i = 0; i < n; ++i) {
      const int f = fixed[static_cast<std::size_t>(i)];
      const double scaled = g[i] / std::max(q(i, i), 1e-300);
      if ((f == -1 && scaled < -tolerance) || (f == +1 && scaled > tolerance)) {
        fixed[static_cast<std::size_t>(i)] = 0;
        released = true;
      }
    }
    if (!released) break;
  }
  return it;
}

}  // namespace toonface
