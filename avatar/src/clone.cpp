#include <avatar/aabb_tree.h>
#include <avatar/clone.h>
#include <avatar/mesh_io.h>
#include <avatar/similarity.h>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace toonface {

namespace {

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// RMS distance of the landmarks from their centroid: the face's size, blind to necks and shoulders.
double landmark_spread(const Points& positions, const std::vector<int>& features) {
  Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
  for (int v : features) c += positions.row(v);
  c /= static_cast<double>(features.size());
  double sum = 0;
  for (int v : features) sum += (positions.row(v) - c).squaredNorm();
  return std::sqrt(sum / static_cast<double>(features.size()));
}

/// The welded component holding \p feature, and the component of every vertex.
struct Parts {
  std::vector<int> to_welded;  // input vertex -> welded vertex
  Mesh welded;
  std::vector<int> component;  // per welded vertex
  int shell = 0;
  int count = 0;
};

Parts split_parts(const Mesh& mesh, int feature, double tolerance) {
  Parts p;
  p.welded = weld(mesh, tolerance, &p.to_welded);
  p.component = connected_components(p.welded, &p.count);
  p.shell = p.component[p.to_welded[feature]];
  return p;
}

/// Triangles of \p mesh whose three corners satisfy \p keep.
template <class Keep>
Triangles select_triangles(const Triangles& triangles, Keep keep) {
  std::vector<int> rows;
  for (Eigen::Index t = 0; t < triangles.rows(); ++t)
    if (keep(triangles(t, 0)) && keep(triangles(t, 1)) && keep(triangles(t, 2))) rows.push_back(int(t));
  Triangles out(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = triangles.row(rows[i]);
  return out;
}

/// A point on a triangle of some mesh.
struct Anchor {
  int a = 0, b = 0, c = 0;
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  template <class M>
  Eigen::Vector3d at(const M& values) const {
    return w[0] * Eigen::Vector3d(values.row(a)) + w[1] * Eigen::Vector3d(values.row(b)) +
           w[2] * Eigen::Vector3d(values.row(c));
  }
};

Anchor anchor_of(const SurfacePoint& sp, const Triangles& triangles) {
  return {triangles(sp.triangle, 0), triangles(sp.triangle, 1), triangles(sp.triangle, 2), sp.barycentric};
}

/// A target part that follows the target's shell by a similarity transform.
struct FollowingPart {
  std::vector<int> vertices;     // target vertices of the part
  std::vector<Anchor> anchors;   // their closest points on the target's shell (target indices)
  Eigen::MatrixX3d anchor_rest;  // those points on the neutral
  Eigen::MatrixX3d rest;         // the part's vertices on the neutral
};

}  // namespace

std::string to_string(CloneMethod method) {
  switch (method) {
    case CloneMethod::grbf:
      return "grbf";
    case CloneMethod::deformation_transfer:
      return "deformation_transfer";
    case CloneMethod::naive:
      return "naive";
  }
  return "?";
}

CloneMethod parse_clone_method(const std::string& name) {
  if (name == "grbf") return CloneMethod::grbf;
  if (name == "deformation-transfer" || name == "deformation_transfer")
    return CloneMethod::deformation_transfer;
  if (name == "naive") return CloneMethod::naive;
  throw std::invalid_argument("unknown cloning method '" + name +
                              "': use grbf, deformation-transfer or naive");
}

struct ExpressionCloner::Impl {
  CloneOptions options;
  int source_vertices = 0, target_vertices = 0;
  RemeshResult remesh;
  Parts source_parts;
  std::vector<Eigen::Matrix3d> jacobians;  // per welded source vertex
  Points result_welded;                    // M0' on the welded source
  double scale = 1.0;
  mutable std::unique_ptr<DeformationTransfer> transfer;  // built on first use

  // Transfer onto the target.
  std::vector<Anchor> lookup;  // per target vertex: where on M0' (source indices); unused for followers
  std::vector<char> follows;   // per target vertex: 1 if in a following part
  std::vector<FollowingPart> following;

  Points welded_delta(const Points& delta) const {
    Points w = Points::Zero(source_parts.welded.vertex_count(), 3);
    for (int v = source_vertices - 1; v >= 0; --v) w.row(source_parts.to_welded[v]) = delta.row(v);
    return w;
  }
  Points unwelded(const Points& welded) const {
    Points out(source_vertices, 3);
    for (int v = 0; v < source_vertices; ++v) out.row(v) = welded.row(source_parts.to_welded[v]);
    return out;
  }
};

ExpressionCloner::ExpressionCloner(const Mesh& source, const std::vector<int>& source_features,
                                   const Mesh& target, const std::vector<int>& target_features,
                                   const CloneOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  m.source_vertices = source.vertex_count();
  m.target_vertices = target.vertex_count();
  // compatible_remesh checks the meshes and the landmarks and names what is wrong.
  m.remesh = compatible_remesh(source, source_features, target, target_features, options.remesh);
  m.scale =
      landmark_spread(target.positions, target_features) / landmark_spread(source.positions, source_features);
  if (!std::isfinite(m.scale) || m.scale <= 0)
    throw std::invalid_argument("the source or target landmarks all lie on one point");

  // Jacobians of the G-RBF map on the welded source (seams must not cut the one-rings).
  m.source_parts = split_parts(source, source_features[0], options.remesh.weld_tolerance);
  const Mesh& w = m.source_parts.welded;
  const int nw = w.vertex_count();
  Points grbf_welded = Points::Zero(nw, 3);
  m.result_welded = Points::Zero(nw, 3);
  for (int v = 0; v < m.source_vertices; ++v) {
    grbf_welded.row(m.source_parts.to_welded[v]) = m.remesh.grbf.positions.row(v);
    m.result_welded.row(m.source_parts.to_welded[v]) = m.remesh.result.positions.row(v);
  }
  std::vector<std::vector<int>> ring(nw);
  for (Eigen::Index t = 0; t < w.triangles.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = w.triangles(t, k), b = w.triangles(t, (k + 1) % 3);
      ring[a].push_back(b);
      ring[b].push_back(a);
    }
  const Points n0 = vertex_normals(w.positions, w.triangles);
  const Points n1 = vertex_normals(grbf_welded, w.triangles);
  m.jacobians.assign(nw, m.scale * Eigen::Matrix3d::Identity());
  for (int v = 0; v < nw; ++v) {
    std::vector<int>& r = ring[v];
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
    if (r.size() < 2) continue;
    const int k = static_cast<int>(r.size());
    Eigen::Matrix3Xd A(3, k + 1), B(3, k + 1);
    double len0 = 0, len1 = 0;
    for (int i = 0; i < k; ++i) {
      A.col(i) = (w.positions.row(r[i]) - w.positions.row(v)).transpose();
      B.col(i) = (grbf_welded.row(r[i]) - grbf_welded.row(v)).transpose();
      len0 += A.col(i).squaredNorm();
      len1 += B.col(i).squaredNorm();
    }
    len0 = std::sqrt(len0 / k);
    len1 = std::sqrt(len1 / k);
    // The normal direction: the source normal goes to the mapped surface's normal, scaled like the
    // edges around it (to first order the geodesic kernel does not change along the normal).
    A.col(k) = len0 * n0.row(v).transpose();
    B.col(k) = len1 * n1.row(v).transpose();
    const Eigen::Matrix3d AAt = A * A.transpose();
    Eigen::FullPivLU<Eigen::Matrix3d> lu(AAt);
    if (lu.rank() < 3 || !(len0 > 0)) continue;
    const Eigen::Matrix3d J = B * A.transpose() * lu.inverse();
    if (J.allFinite()) m.jacobians[v] = J;
  }
  // One-ring differences of a map built on heat-method distances are noisy at the scale of an edge
  // (crumpled lips where the landmarks crowd): average the field over the surface, then keep each
  // stretch within a factor of the global scale so that no vertex is flung.
  for (int it = 0; it < options.jacobian_smoothing; ++it) {
    std::vector<Eigen::Matrix3d> next(m.jacobians);
    for (int v = 0; v < nw; ++v) {
      if (ring[v].empty()) continue;
      Eigen::Matrix3d sum = m.jacobians[v];
      for (int u : ring[v]) sum += m.jacobians[u];
      next[v] = sum / static_cast<double>(ring[v].size() + 1);
    }
    m.jacobians.swap(next);
  }
  for (Eigen::Matrix3d& J : m.jacobians) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Vector3d sv = svd.singularValues();
    for (int k = 0; k < 3; ++k)
      sv[k] = std::clamp(sv[k], m.scale / options.max_stretch, m.scale * options.max_stretch);
    J = svd.matrixU() * sv.asDiagonal() * svd.matrixV().transpose();
  }

  // Where each target vertex lies on M0'.
  const double diag = bounding_box(target.positions).diagonal();
  std::vector<char> source_on_shell(m.source_vertices, 0);
  for (int v : m.remesh.shell) source_on_shell[v] = 1;
  const Triangles shell_triangles =
      select_triangles(source.triangles, [&](int v) { return source_on_shell[v]; });
  const AabbTree shell_tree(m.remesh.result.positions, shell_triangles);
  // Source parts (eyes, teeth) only: a target part may match one of them, never the skin.
  const Triangles part_triangles =
      select_triangles(source.triangles, [&](int v) { return !source_on_shell[v]; });
  const AabbTree part_tree =
      part_triangles.rows() > 0 ? AabbTree(m.remesh.result.positions, part_triangles) : AabbTree();
  Parts tp = split_parts(target, target_features[0], options.remesh.weld_tolerance);
  std::vector<char> target_on_shell(m.target_vertices, 0);
  for (int v = 0; v < m.target_vertices; ++v) target_on_shell[v] = tp.component[tp.to_welded[v]] == tp.shell;
  const Triangles target_shell_triangles =
      select_triangles(target.triangles, [&](int v) { return target_on_shell[v]; });
  const AabbTree target_shell_tree(target.positions, target_shell_triangles);
  m.lookup.assign(m.target_vertices, Anchor{});
  m.follows.assign(m.target_vertices, 0);
  std::vector<std::vector<int>> parts(tp.count);
  // Normals on the welded target (seams would tear them) and per triangle of M0's shell.
  Points target_normals = vertex_normals(tp.welded.positions, tp.welded.triangles);
  Points shell_normals(shell_triangles.rows(), 3);
  for (Eigen::Index t = 0; t < shell_triangles.rows(); ++t) {
    const Eigen::Vector3d a = m.remesh.result.positions.row(shell_triangles(t, 0)),
                          b = m.remesh.result.positions.row(shell_triangles(t, 1)),
                          c = m.remesh.result.positions.row(shell_triangles(t, 2));
    shell_normals.row(t) = (b - a).cross(c - a).normalized().transpose();
  }
  for (int v = 0; v < m.target_vertices; ++v) {
    if (target_on_shell[v]) {
      const Eigen::Vector3d p = target.positions.row(v);
      const Eigen::Vector3d n = target_normals.row(tp.to_welded[v]).transpose();
      SurfacePoint best = shell_tree.closest_point(p);
      // Where lips or eyelids touch, the closest point may be on the facing surface (inner upper lip
      // for an outer lower lip): then take the nearest hit along the normal that faces the same way.
      if (best.found() && best.distance > 1e-4 * diag && shell_normals.row(best.triangle).dot(n) < 0.2 &&
          n.squaredNorm() > 0.5) {
        for (double sign : {1.0, -1.0}) {
          SurfacePoint hit = shell_tree.intersect(p, sign * n);
          if (hit.found() && shell_normals.row(hit.triangle).dot(n) >= 0.2 &&
              hit.distance < 5 * best.distance + 0.01 * diag &&
              (shell_normals.row(best.triangle).dot(n) < 0.2 || hit.distance < best.distance))
            best = hit;
        }
      }
      m.lookup[v] = anchor_of(best, shell_triangles);
    } else {
      parts[tp.component[tp.to_welded[v]]].push_back(v);
    }
  }
  for (const std::vector<int>& part : parts) {
    if (part.empty()) continue;
    // A part the source has too (within tolerance everywhere) is looked up; any other follows the shell.
    bool matched = !part_tree.empty();
    std::vector<Anchor> found;
    for (size_t i = 0; matched && i < part.size(); ++i) {
      SurfacePoint sp = part_tree.closest_point(target.positions.row(part[i]));
      matched = sp.found() && sp.distance <= options.part_match_tolerance * diag;
      if (matched) found.push_back(anchor_of(sp, part_triangles));
    }
    if (matched) {
      for (size_t i = 0; i < part.size(); ++i) m.lookup[part[i]] = found[i];
      continue;
    }
    FollowingPart f;
    f.vertices = part;
    f.anchor_rest.resize(static_cast<Eigen::Index>(part.size()), 3);
    f.rest.resize(f.anchor_rest.rows(), 3);
    for (size_t i = 0; i < part.size(); ++i) {
      m.follows[part[i]] = 1;
      f.anchors.push_back(
          anchor_of(target_shell_tree.closest_point(target.positions.row(part[i])), target_shell_triangles));
      f.anchor_rest.row(static_cast<Eigen::Index>(i)) = f.anchors.back().at(target.positions).transpose();
      f.rest.row(static_cast<Eigen::Index>(i)) = target.positions.row(part[i]);
    }
    m.following.push_back(std::move(f));
  }
}

ExpressionCloner::~ExpressionCloner() = default;

const RemeshResult& ExpressionCloner::remesh() const { return impl_->remesh; }

double ExpressionCloner::scale() const { return impl_->scale; }

Points ExpressionCloner::clone(const Points& source_delta, CloneMethod method) const {
  const Impl& m = *impl_;
  if (source_delta.rows() != m.source_vertices)
    throw std::invalid_argument("expression has " + std::to_string(source_delta.rows()) +
                                " vertices, the source neutral has " + std::to_string(m.source_vertices));
  switch (method) {
    case CloneMethod::naive:
      return m.scale * source_delta;
    case CloneMethod::grbf: {
      // Eq. 15, f(V_i) - f(V0), to first order in the displacement: J_v (V_i - V0).
      Points d = m.welded_delta(source_delta);
      for (Eigen::Index v = 0; v < d.rows(); ++v)
        d.row(v) = (m.jacobians[v] * d.row(v).transpose()).transpose();
      return m.unwelded(d);
    }
    case CloneMethod::deformation_transfer: {
      if (!m.transfer)
        m.transfer = std::make_unique<DeformationTransfer>(m.source_parts.welded.positions, m.result_welded,
                                                           m.source_parts.welded.triangles);
      const Points d = m.welded_delta(source_delta);
      return m.unwelded(m.transfer->transfer(d, m.scale * d));
    }
  }
  throw std::invalid_argument("unknown cloning method");
}

Points ExpressionCloner::transfer(const Points& cloned_delta) const {
  const Impl& m = *impl_;
  if (cloned_delta.rows() != m.source_vertices)
    throw std::invalid_argument("cloned displacement has " + std::to_string(cloned_delta.rows()) +
                                " rows, the remeshed source has " + std::to_string(m.source_vertices));
  Points out = Points::Zero(m.target_vertices, 3);
  for (int v = 0; v < m.target_vertices; ++v)
    if (!m.follows[v]) out.row(v) = m.lookup[v].at(cloned_delta).transpose();
  // Parts inside the head (eyeballs, teeth) move rigidly with the shell around them.
  for (const FollowingPart& f : m.following) {
    Eigen::MatrixX3d moved = f.anchor_rest;
    for (size_t i = 0; i < f.anchors.size(); ++i)
      moved.row(static_cast<Eigen::Index>(i)) += f.anchors[i].at(out).transpose();
    const Similarity T = fit_following(f.anchor_rest, moved);
    for (size_t i = 0; i < f.vertices.size(); ++i) {
      const Eigen::Vector3d p = f.rest.row(static_cast<Eigen::Index>(i)).transpose();
      out.row(f.vertices[i]) = (T.apply(p) - p).transpose();
    }
  }
  return out;
}

ClonedRig clone_rig(const BlendshapeRig& source, const Mesh& target, const Image& target_texture,
                    const CloneOptions& options, const CloneProgress& progress) {
  const auto start = std::chrono::steady_clock::now();
  validate(source);  // shapes with other vertex counts, NaN offsets
  if (source.expressions.size() == 0)
    throw std::invalid_argument("rig '" + source.name + "' has no expressions to clone");
  if (source.neutral.features.empty())
    throw std::invalid_argument("rig '" + source.name + "' has no landmarks on its neutral");
  if (target.features.empty())
    throw std::invalid_argument("the target mesh has no landmarks (annotate it or give a landmark file)");
  validate(target, "target mesh");
  ClonedRig out;
  ExpressionCloner cloner(source.neutral, source.neutral.features, target, target.features, options);
  out.seconds_remesh = cloner.remesh().seconds_total;
  out.seconds_setup = since(start) - out.seconds_remesh;
  const auto t = std::chrono::steady_clock::now();
  out.on_source.name = source.name + "@target";
  out.on_source.neutral = cloner.remesh().result;
  out.on_source.neutral.features = source.neutral.features;
  out.on_source.texture = source.texture;
  out.on_target.name = source.name + "->target";
  out.on_target.neutral = target;
  out.on_target.texture = target_texture;
  const int count = source.expressions.size();
  for (int i = 0; i < count; ++i) {
    Points cloned = cloner.clone(source.expressions.deltas[i], options.method);
    out.on_target.expressions.names.push_back(source.expressions.names[i]);
    out.on_target.expressions.deltas.push_back(cloner.transfer(cloned));
    out.on_source.expressions.names.push_back(source.expressions.names[i]);
    out.on_source.expressions.deltas.push_back(std::move(cloned));
    if (progress) progress(i + 1, count);
  }
  out.seconds_clone = since(t);
  out.seconds_total = since(start);
  return out;
}

}  // namespace toonface
