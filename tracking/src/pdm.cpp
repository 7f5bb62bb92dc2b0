// Similarity alignment, generalized Procrustes analysis and the point distribution model.
#include "tracking/asm.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <stdexcept>

namespace toonface {

Landmarks Similarity::apply(const Landmarks& s) const {
  Landmarks out;
  out.col(0) = a * s.col(0) - b * s.col(1);
  out.col(1) = b * s.col(0) + a * s.col(1);
  out.col(0).array() += tx;
  out.col(1).array() += ty;
  return out;
}

Similarity Similarity::inverse() const {
  float d = a * a + b * b;
  Similarity inv;
  inv.a = a / d;
  inv.b = -b / d;
  inv.tx = -(inv.a * tx - inv.b * ty);
  inv.ty = -(inv.b * tx + inv.a * ty);
  return inv;
}

float Similarity::scale() const { return std::sqrt(a * a + b * b); }

Similarity Similarity::after(const Similarity& f) const {
  Similarity r;
  r.a = a * f.a - b * f.b;
  r.b = a * f.b + b * f.a;
  r.tx = a * f.tx - b * f.ty + tx;
  r.ty = b * f.tx + a * f.ty + ty;
  return r;
}

Similarity align_similarity(const Landmarks& from, const Landmarks& to) {
  Eigen::RowVector2f cf = from.colwise().mean(), ct = to.colwise().mean();
  double sxx = 0, sdot = 0, scross = 0;
  for (int k = 0; k < kNumLandmarks; ++k) {
    double x = from(k, 0) - cf.x(), y = from(k, 1) - cf.y();
    double u = to(k, 0) - ct.x(), v = to(k, 1) - ct.y();
    sxx += x * x + y * y;
    sdot += x * u + y * v;
    scross += x * v - y * u;
  }
  Similarity s;
  if (sxx <= 0) {
    s.tx = ct.x() - cf.x();
    s.ty = ct.y() - cf.y();
    return s;
  }
  s.a = static_cast<float>(sdot / sxx);
  s.b = static_cast<float>(scross / sxx);
  s.tx = ct.x() - (s.a * cf.x() - s.b * cf.y());
  s.ty = ct.y() - (s.b * cf.x() + s.a * cf.y());
  return s;
}

namespace {
Landmarks centred_unit(const Landmarks& s) {
  Landmarks c = s.rowwise() - s.colwise().mean();
  float n = c.norm();
  return n > 0 ? Landmarks(c / n) : c;
}
}  // namespace

std::vector<Landmarks> generalized_procrustes(const std::vector<Landmarks>& shapes, Landmarks* mean_out,
                                              int max_iterations) {
  if (shapes.empty()) throw std::invalid_argument("generalized_procrustes: no shapes");
  // The frame's orientation is fixed by the first shape, turned so that its outer eye corners are
  // level: the mean face is upright, so a start shape can be placed in a box without rotation.
  Landmarks reference = centred_unit(shapes.front());
  Eigen::RowVector2f eyes = reference.row(45) - reference.row(36);
  if (eyes.norm() > 0) {
    float c = eyes.x() / eyes.norm(), s = eyes.y() / eyes.norm();
    reference = Similarity{c, -s, 0.f, 0.f}.apply(reference);
  }
  Landmarks mean = reference;
  std::vector<Landmarks> aligned(shapes.size());
  for (int it = 0; it < max_iterations; ++it) {
    Eigen::Matrix<double, kNumLandmarks, 2> sum = Eigen::Matrix<double, kNumLandmarks, 2>::Zero();
    for (size_t i = 0; i < shapes.size(); ++i) {
      aligned[i] = align_similarity(shapes[i], mean).apply(shapes[i]);
      sum += aligned[i].cast<double>();
    }
    Landmarks next = centred_unit((sum / static_cast<double>(shapes.size())).cast<float>());
    // Keep the mean's orientation fixed to the reference (GPA is defined up to a similarity).
    Similarity fix = align_similarity(next, reference);
    next = centred_unit(fix.apply(next));
    float change = (next - mean).norm();
    mean = next;
    if (change < 1e-6f) break;
  }
  for (size_t i = 0; i < shapes.size(); ++i) aligned[i] = align_similarity(shapes[i], mean).apply(shapes[i]);
  if (mean_out) *mean_out = mean;
  return aligned;
}

Landmarks PointDistributionModel::shape(const Eigen::VectorXf& b) const {
  Eigen::VectorXf v = Eigen::Map<const Eigen::VectorXf>(mean.data(), 2 * kNumLandmarks) + modes * b;
  return Eigen::Map<const Landmarks>(v.data());
}

void PointDistributionModel::clamp(Eigen::VectorXf& b, float limit) const {
  for (int i = 0; i < b.size(); ++i) {
    float m = limit * std::sqrt(variances[i]);
    b[i] = std::clamp(b[i], -m, m);
  }
}

PointDistributionModel build_pdm(const std::vector<Landmarks>& shapes, float variance_kept) {
  if (shapes.size() < 2) throw std::invalid_argument("build_pdm: needs at least 2 shapes");
  PointDistributionModel pdm;
  std::vector<Landmarks> aligned = generalized_procrustes(shapes, &pdm.mean);
  const int d = 2 * kNumLandmarks;
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(d, d);
  Eigen::Map<const Eigen::VectorXf> mean(pdm.mean.data(), d);
  for (const Landmarks& s : aligned) {
    Eigen::VectorXd x = (Eigen::Map<const Eigen::VectorXf>(s.data(), d) - mean).cast<double>();
    cov.noalias() += x * x.transpose();
  }
  cov /= static_cast<double>(aligned.size());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  Eigen::VectorXd values = eig.eigenvalues().reverse();
  Eigen::MatrixXd vectors = eig.eigenvectors().rowwise().reverse();
  double total = values.cwiseMax(0.0).sum(), acc = 0;
  int k = 0;
  while (k < d && acc < variance_kept * total) acc += std::max(values[k++], 0.0);
  k = std::max(k, 1);
  pdm.modes = vectors.leftCols(k).cast<float>();
  pdm.variances = values.head(k).cwiseMax(1e-12).cast<float>();
  return pdm;
}

PdmFit fit_pdm(const PointDistributionModel& pdm, const Landmarks& shape, float clamp_limit, int iterations) {
  const int d = 2 * kNumLandmarks;
  PdmFit fit;
  fit.params = Eigen::VectorXf::Zero(pdm.num_modes());
  Eigen::Map<const Eigen::VectorXf> mean(pdm.mean.data(), d);
  for (int it = 0; it < iterations; ++it) {
    Landmarks model = pdm.shape(fit.params);
    fit.pose = align_similarity(model, shape);
    Landmarks local = fit.pose.inverse().apply(shape);
    fit.params = pdm.modes.transpose() * (Eigen::Map<const Eigen::VectorXf>(local.data(), d) - mean);
    pdm.clamp(fit.params, clamp_limit);
  }
  // Final pose for the clamped parameters.
  fit.pose = align_similarity(pdm.shape(fit.params), shape);
  return fit;
}

Landmarks pdm_shape(const PointDistributionModel& pdm, const PdmFit& fit) {
  return fit.pose.apply(pdm.shape(fit.params));
}

}  // namespace toonface
