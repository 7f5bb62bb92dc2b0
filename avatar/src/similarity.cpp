#include <avatar/similarity.h>

#include <Eigen/SVD>

#include <stdexcept>
#include <string>

namespace toonface {

Points Similarity::apply(const Points& points) const {
  Points out = points * (scale * rotation).transpose();
  out.rowwise() += translation.transpose();
  return out;
}

Similarity fit_similarity(const Points& from, const Points& to) {
  if (from.rows() != to.rows() || from.rows() < 3)
    throw std::invalid_argument("similarity fit needs two equal sets of >= 3 points, got " +
                                std::to_string(from.rows()) + " and " + std::to_string(to.rows()));
  const Eigen::RowVector3d mf = from.colwise().mean(), mt = to.colwise().mean();
  const Eigen::MatrixX3d a = from.rowwise() - mf, b = to.rowwise() - mt;
  const Eigen::Matrix3d cov = b.transpose() * a;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d = Eigen::Vector3d::Ones();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d[2] = -1;
  Similarity s;
  s.rotation = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  const double var = a.squaredNorm();
  s.scale = var > 0 ? svd.singularValues().dot(d) / var : 1.0;
  s.translation = mt.transpose() - s.scale * s.rotation * mf.transpose();
  return s;
}

Similarity fit_following(const Points& from, const Points& to) {
  if (from.rows() != to.rows())
    throw std::invalid_argument("fit_following: " + std::to_string(from.rows()) + " and " +
                                std::to_string(to.rows()) + " points");
  if (from.rows() >= 3) return fit_similarity(from, to);
  Similarity s;
  if (from.rows() > 0) s.translation = (to.colwise().mean() - from.colwise().mean()).transpose();
  return s;
}

}  // namespace toonface
