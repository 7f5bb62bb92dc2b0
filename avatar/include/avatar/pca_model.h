#pragma once
/// \file pca_model.h
/// \brief A PCA head model (paper Eq. 9): S = mean + sum_k c_k e_k, built from heads of one topology.

#include <avatar/mesh.h>

#include <string>
#include <vector>

namespace toonface {

/// \brief A linear head model from principal component analysis.
///
/// Represents: heads of one topology as mean + modes * c (positions flattened x0 y0 z0 x1 ...).
/// Requires: modes has orthonormal columns, variances descending and non-negative, one per mode.
/// Ensures: reconstruct(model, zero) is the mean; project(reconstruct(c)) == c (orthonormal modes).
/// Coefficients are in the units of the positions; divide by sqrt(variances) for N(0,1) ones.
struct PcaModel {
  Eigen::VectorXd mean;         ///< 3n
  Eigen::MatrixXd modes;        ///< 3n x k, orthonormal columns, by decreasing variance
  Eigen::VectorXd variances;    ///< k eigenvalues of the training covariance
  double total_variance = 0.0;  ///< sum of all eigenvalues (so kept fractions can be reported)
  int training_heads = 0;       ///< how many heads built it
  Triangles triangles;          ///< the shared topology (may be empty)
  std::vector<int> landmarks;   ///< e.g. the 68 iBUG vertices (may be empty)

  int vertex_count() const { return static_cast<int>(mean.size() / 3); }
  int mode_count() const { return static_cast<int>(modes.cols()); }
  /// Fraction of the total variance the first \p k modes keep.
  double kept_fraction(int k) const;
};

/// \brief Builds the model from \p heads (all the same vertex count), keeping the fewest modes whose
/// variance reaches \p kept_variance of the total (at most \p max_modes when > 0). Uses the Gram
/// matrix (heads x heads), so it is cheap when there are far fewer heads than coordinates.
/// \throw std::invalid_argument if fewer than 2 heads, vertex counts differ (naming the head), a
/// coordinate is not finite, or kept_variance is outside (0, 1].
PcaModel build_pca(const std::vector<Points>& heads, double kept_variance = 0.98, int max_modes = 0);

/// \brief The exact model of a linear identity space: heads base + sum_k a_k deltas[k] with a_k ~ N(0, 1)
/// (ICT-FaceKit's and the built-in family's identity modes) have covariance D D^T, D = [deltas]; its
/// eigenvectors come from the small Gram matrix D^T D. No sampling, so it takes well under a second.
/// Keeps modes as build_pca does; training_heads is 0.
/// \throw std::invalid_argument if there are no deltas, their vertex counts differ from base, or
/// kept_variance is outside (0, 1].
PcaModel pca_from_identity_space(const Points& base, const std::vector<Points>& deltas,
                                 double kept_variance = 1.0, int max_modes = 0);

/// \brief mean + modes * coefficients (the first coefficients.size() modes). \pre size <= mode_count().
Points reconstruct(const PcaModel& model, const Eigen::VectorXd& coefficients);

/// \brief The least-squares coefficients of \p head (modes^T (head - mean)).
/// \throw std::invalid_argument if the vertex count differs.
Eigen::VectorXd project(const PcaModel& model, const Points& head);

/// \brief Writes the model (binary, little-endian, magic "TFPCA1\0\0"). \throw std::runtime_error.
void save_pca(const PcaModel& model, const std::string& path);

/// \brief Reads a model written by save_pca.
/// \throw std::runtime_error naming the file: missing, wrong magic/version, implausible counts,
/// truncated or trailing bytes, non-finite numbers, out-of-range triangle or landmark indices.
PcaModel load_pca(const std::string& path);

}  // namespace toonface
