#include <avatar/rig_blender.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace toonface {

RigBlender::SparseShape RigBlender::sparsify(const Points& delta, double tolerance) {
  SparseShape shape;
  for (Eigen::Index v = 0; v < delta.rows(); ++v) {
    if (delta.row(v).cwiseAbs().maxCoeff() <= tolerance) continue;
    shape.vertices.push_back(static_cast<int>(v));
    for (int k = 0; k < 3; ++k) shape.offsets.push_back(static_cast<float>(delta(v, k)));
  }
  return shape;
}

RigBlender::RigBlender(const BlendshapeRig& rig, double sparsity) : rig_name_(rig.name) {
  validate(rig);
  if (!(sparsity >= 0))
    throw std::invalid_argument("blend sparsity must be >= 0, got " + std::to_string(sparsity));
  const Points& p0 = rig.neutral.positions;
  neutral_ = p0.cast<float>();
  base_ = neutral_;
  positions_ = neutral_;
  const double tolerance = sparsity * std::max(bounding_box(p0).diagonal(), 1e-12);
  for (const Points& delta : rig.expressions.deltas) shapes_.push_back(sparsify(delta, tolerance));
  for (const Points& delta : rig.identities.deltas) identities_.push_back(sparsify(delta, tolerance));
  triangles_ = rig.neutral.triangles;
  // Exact welding: a seam's copies of a vertex share its position bit for bit, in every shape.
  welded_normals_ = WeldedNormals(triangles_, weld_map(p0, 0.0));
  welded_normals_.compute(positions_, normals_);
}

void RigBlender::set_identity(const Eigen::VectorXd& identity) {
  if (identity.size() > static_cast<Eigen::Index>(identities_.size()))
    throw std::invalid_argument("rig '" + rig_name_ + "' has " + std::to_string(identities_.size()) +
                                " identity modes, got " + std::to_string(identity.size()) + " coefficients");
  if (!identity.allFinite()) throw std::invalid_argument("identity coefficients must be finite");
  PointsF base = neutral_;
  float* b = base.data();
  for (Eigen::Index k = 0; k < identity.size(); ++k) {
    const float a = static_cast<float>(identity[k]);
    if (a == 0.f) continue;
    const SparseShape& s = identities_[size_t(k)];
    for (size_t j = 0; j < s.vertices.size(); ++j)
      for (int c = 0; c < 3; ++c) b[3 * size_t(s.vertices[j]) + c] += a * s.offsets[3 * j + c];
  }
  base_ = std::move(base);
}

void RigBlender::set_triangles(Triangles triangles) {
  if (triangles.size() > 0 && (triangles.minCoeff() < 0 || triangles.maxCoeff() >= vertex_count()))
    throw std::invalid_argument("rig '" + rig_name_ + "': a triangle index is outside [0, " +
                                std::to_string(vertex_count()) + ")");
  welded_normals_ = WeldedNormals(triangles, welded_normals_.weld());
  triangles_ = std::move(triangles);
}

void RigBlender::blend(const Eigen::VectorXd& weights) {
  if (weights.size() != static_cast<Eigen::Index>(shapes_.size()))
    throw std::invalid_argument("rig '" + rig_name_ + "' has " + std::to_string(shapes_.size()) +
                                " expressions, got " + std::to_string(weights.size()) + " weights");
  if (!weights.allFinite()) throw std::invalid_argument("blendshape weights must be finite");
  positions_ = base_;
  last_applied_offsets_ = 0;
  float* positions = positions_.data();
  for (size_t i = 0; i < shapes_.size(); ++i) {
    const float w = static_cast<float>(weights[Eigen::Index(i)]);
    if (w == 0.f) continue;
    const SparseShape& s = shapes_[i];
    const float* offset = s.offsets.data();
    for (int v : s.vertices) {
      float* p = positions + 3 * size_t(v);
      p[0] += w * offset[0];
      p[1] += w * offset[1];
      p[2] += w * offset[2];
      offset += 3;
    }
    last_applied_offsets_ += static_cast<long>(s.vertices.size());
  }
  welded_normals_.compute(positions_, normals_);
}

}  // namespace toonface
