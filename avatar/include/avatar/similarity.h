#pragma once
/// \file similarity.h
/// \brief Similarity transforms fitted to point correspondences (Umeyama 1991).

#include <avatar/mesh.h>

namespace toonface {

/// \brief A similarity transform x -> scale * rotation * x + translation.
///
/// Represents: a uniform scale, a proper rotation and a translation. Default: the identity.
struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  /// The transformed point.
  Eigen::Vector3d apply(const Eigen::Vector3d& point) const { return scale * rotation * point + translation; }
  /// The transformed points (rows).
  Points apply(const Points& points) const;
};

/// \brief The similarity that maps the rows of \p from onto those of \p to in least squares
/// (Umeyama 1991; a proper rotation). \throw std::invalid_argument if the counts differ or are < 3.
Similarity fit_similarity(const Points& from, const Points& to);

/// \brief How a separate part (an eyeball, the teeth) follows the surface around it: fit_similarity for
/// 3 or more anchor points, the mean offset for 1 or 2, the identity for none.
/// \throw std::invalid_argument if the counts differ.
Similarity fit_following(const Points& from, const Points& to);

}  // namespace toonface
