#include <avatar/aabb_tree.h>
#include <avatar/mesh_io.h>
#include <avatar/remesh.h>
#include <avatar/similarity.h>

#include <Eigen/SVD>

#include <chrono>
#include <random>
#include <set>
#include <stdexcept>

namespace toonface {

namespace {

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

RemeshResult compatible_remesh(const Mesh& source, const std::vector<int>& source_features,
                               const Mesh& target, const std::vector<int>& target_features,
                               const RemeshOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  validate(source, "source mesh");
  validate(target, "target mesh");
  if (source_features.size() != target_features.size())
    throw std::invalid_argument("source has " + std::to_string(source_features.size()) +
                                " landmarks, target has " + std::to_string(target_features.size()) +
                                ": they must correspond one to one");
  check_landmarks(source_features, source.vertex_count(), "source landmarks");
  check_landmarks(target_features, target.vertex_count(), "target landmarks");

  // Weld, and find the shell: the welded component that holds the features.
  std::vector<int> to_welded;
  Mesh welded = weld(source, options.weld_tolerance, &to_welded);
  std::vector<int> comp = connected_components(welded);
  const int shell_id = comp[to_welded[source_features[0]]];
  std::vector<int> welded_features;
  for (size_t k = 0; k < source_features.size(); ++k) {
    int w = to_welded[source_features[k]];
    if (comp[w] != shell_id)
      throw std::invalid_argument("source landmark " + std::to_string(k) + " (vertex " +
                                  std::to_string(source_features[k]) +
                                  ") is on a separate part from landmark 0");
    welded_features.push_back(w);
  }
  if (std::set<int>(welded_features.begin(), welded_features.end()).size() != welded_features.size())
    throw std::invalid_argument("two source landmarks are the same point once duplicate vertices are welded");
  std::vector<int> shell_vertices, welded_to_shell(welded.vertex_count(), -1);
  for (int v = 0; v < welded.vertex_count(); ++v)
    if (comp[v] == shell_id) {
      welded_to_shell[v] = static_cast<int>(shell_vertices.size());
      shell_vertices.push_back(v);
    }
  Mesh shell = submesh(welded, shell_vertices);
  std::vector<int> shell_features;
  for (int w : welded_features) shell_features.push_back(welded_to_shell[w]);
  // The target's shell likewise: the welded components holding its features. Its other parts (eyes,
  // teeth, hair) are not surface to fit: a skin pulled onto them would wrap the eyeballs.
  std::vector<int> target_to_welded;
  const Mesh target_welded = weld(target, options.weld_tolerance, &target_to_welded);
  const std::vector<int> target_comp = connected_components(target_welded);
  std::set<int> target_parts;
  for (int f : target_features) target_parts.insert(target_comp[target_to_welded[f]]);
  std::vector<int> target_keep;
  for (int v = 0; v < target_welded.vertex_count(); ++v)
    if (target_parts.count(target_comp[v])) target_keep.push_back(v);
  const Mesh target_shell = submesh(target_welded, target_keep);

  Points target_points(static_cast<Eigen::Index>(target_features.size()), 3);
  for (size_t k = 0; k < target_features.size(); ++k)
    target_points.row(static_cast<Eigen::Index>(k)) = target.positions.row(target_features[k]);

  RemeshResult out;
  auto t = std::chrono::steady_clock::now();
  RbfDeformation rbf(shell.positions, shell.triangles, shell_features, options.rbf);
  out.seconds_geodesic = since(t);  // the kernel (geodesic distances) dominates construction
  t = std::chrono::steady_clock::now();
  Points grbf_shell = rbf.deform(target_points);
  out.seconds_grbf = since(t);

  Points opt_shell = grbf_shell;
  t = std::chrono::steady_clock::now();
  if (options.optimize)
    out.steps = optimize_mesh(opt_shell, shell.triangles, shell_features, target_points, target_shell,
                              options.optimization);
  out.seconds_optimize = since(t);
  t = std::chrono::steady_clock::now();
  if (options.optimize)
    out.untangle =
        untangle_mesh(opt_shell, grbf_shell, shell.triangles, shell_features, target_shell, options.untangle);
  out.seconds_untangle = since(t);

  // Other parts follow the shell by a similarity fit to the shell vertices around them.
  auto place = [&](const Points& shell_result) {
    Points welded_result = welded.positions;
    for (size_t i = 0; i < shell_vertices.size(); ++i)
      welded_result.row(shell_vertices[i]) = shell_result.row(static_cast<Eigen::Index>(i));
    const int ncomp = *std::max_element(comp.begin(), comp.end()) + 1;
    if (ncomp > 1) {
      const AabbTree shell_tree(shell.positions, shell.triangles);
      for (int c = 0; c < ncomp; ++c) {
        if (c == shell_id) continue;
        std::vector<int> part;
        for (int v = 0; v < welded.vertex_count(); ++v)
          if (comp[v] == c) part.push_back(v);
        // Anchor points: the closest shell points of the part's vertices, as barycentric combinations,
        // taken before and after.
        Eigen::MatrixX3d before(static_cast<Eigen::Index>(part.size()), 3), after(before.rows(), 3);
        for (size_t i = 0; i < part.size(); ++i) {
          SurfacePoint sp = shell_tree.closest_point(welded.positions.row(part[i]));
          Eigen::Vector3d b = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
          for (int k = 0; k < 3; ++k) {
            int sv = shell.triangles(sp.triangle, k);
            b += sp.barycentric[k] * Eigen::Vector3d(shell.positions.row(sv));
            a += sp.barycentric[k] * Eigen::Vector3d(shell_result.row(sv));
          }
          before.row(static_cast<Eigen::Index>(i)) = b.transpose();
          after.row(static_cast<Eigen::Index>(i)) = a.transpose();
        }
        const Similarity T = fit_following(before, after);
        for (int v : part)
          welded_result.row(v) = T.apply(Eigen::Vector3d(welded.positions.row(v).transpose())).transpose();
      }
    }
    Mesh m = source;
    for (int v = 0; v < source.vertex_count(); ++v) m.positions.row(v) = welded_result.row(to_welded[v]);
    m.features = source_features;
    return m;
  };
  out.grbf = place(grbf_shell);
  out.result = place(opt_shell);
  for (int v = 0; v < source.vertex_count(); ++v)
    if (comp[to_welded[v]] == shell_id) out.shell.push_back(v);
  out.target_shell = target_shell;
  out.seconds_total = since(start);
  return out;
}

namespace {
std::vector<Eigen::Vector3d> sample_surface(const Mesh& m, int count, unsigned seed) {
  std::vector<Eigen::Vector3d> pts;
  for (int v = 0; v < m.vertex_count(); ++v) pts.push_back(m.positions.row(v));
  Eigen::VectorXd areas = triangle_areas(m.positions, m.triangles);
  if (areas.sum() <= 0) return pts;
  std::mt19937 rng(seed);
  std::discrete_distribution<int> pick(areas.data(), areas.data() + areas.size());
  std::uniform_real_distribution<double> uni(0, 1);
  for (int s = 0; s < count; ++s) {
    int t = pick(rng);
    double r1 = std::sqrt(uni(rng)), r2 = uni(rng);
    Eigen::Vector3d a = m.positions.row(m.triangles(t, 0)), b = m.positions.row(m.triangles(t, 1)),
                    c = m.positions.row(m.triangles(t, 2));
    pts.push_back((1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c);
  }
  return pts;
}
}  // namespace

SurfaceDistance surface_distance(const Mesh& a, const Mesh& b, int samples, unsigned seed,
                                 bool overlap_only) {
  SurfaceDistance d;
  auto one_way = [&](const Mesh& from, const Mesh& to, double& rms, double& overhang) {
    AabbTree tree(to.positions, to.triangles);
    const std::vector<unsigned char> boundary = boundary_edge_flags(to.triangles);
    std::vector<Eigen::Vector3d> pts = sample_surface(from, samples, seed);
    double sum = 0;
    long counted = 0, over = 0;
    for (const auto& p : pts) {
      SurfacePoint c = tree.closest_point(p);
      if (overlap_only && on_boundary(c, boundary) && c.distance > 0) {
        ++over;
        continue;
      }
      sum += c.distance * c.distance;
      ++counted;
      d.hausdorff = std::max(d.hausdorff, c.distance);
    }
    rms = counted ? std::sqrt(sum / static_cast<double>(counted)) : 0.0;
    overhang = static_cast<double>(over) / static_cast<double>(pts.size());
  };
  one_way(a, b, d.rms_a_to_b, d.overhang_a);
  one_way(b, a, d.rms_b_to_a, d.overhang_b);
  return d;
}

Eigen::VectorXd triangle_quality(const Points& P, const Triangles& T) {
  Eigen::VectorXd q(T.rows());
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d a = P.row(T(t, 0)), b = P.row(T(t, 1)), c = P.row(T(t, 2));
    const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm();
    const double s = 0.5 * (la + lb + lc);
    const double area = 0.5 * (b - a).cross(c - a).norm();
    // r = area / s, R = la lb lc / (4 area): 2r/R = 8 area^2 / (s la lb lc).
    const double denom = s * la * lb * lc;
    q[t] = denom > 0 ? 8.0 * area * area / denom : 0.0;
  }
  return q;
}

int flipped_triangles(const Points& ref, const Points& P, const Triangles& T) {
  int flipped = 0;
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    auto normal = [&](const Points& X) {
      Eigen::Vector3d a = X.row(T(t, 0)), b = X.row(T(t, 1)), c = X.row(T(t, 2));
      return Eigen::Vector3d((b - a).cross(c - a));
    };
    if (normal(ref).dot(normal(P)) < 0) ++flipped;
  }
  return flipped;
}

}  // namespace toonface
