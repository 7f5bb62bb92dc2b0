#include <avatar/mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

namespace toonface {

BoundingBox bounding_box(const Points& positions) {
  if (positions.rows() == 0) throw std::invalid_argument("bounding box of an empty point set");
  BoundingBox box;
  box.min = positions.colwise().minCoeff().transpose();
  box.max = positions.colwise().maxCoeff().transpose();
  return box;
}

void validate(const Mesh& mesh, const std::string& what) {
  const int n = mesh.vertex_count();
  if (n == 0) throw std::invalid_argument(what + " has no vertices");
  if (mesh.triangle_count() == 0) throw std::invalid_argument(what + " has no faces");
  if (!mesh.positions.allFinite()) {
    for (int v = 0; v < n; ++v)
      if (!mesh.positions.row(v).allFinite())
        throw std::invalid_argument(what + ": vertex " + std::to_string(v) +
                                    " has a NaN or infinite coordinate");
  }
  for (int t = 0; t < mesh.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      int v = mesh.triangles(t, k);
      if (v < 0 || v >= n)
        throw std::invalid_argument(what + ": triangle " + std::to_string(t) + " uses vertex " +
                                    std::to_string(v) + ", out of range [0, " + std::to_string(n) + ")");
    }
  if (mesh.has_uvs() && mesh.uvs.rows() != n)
    throw std::invalid_argument(what + ": " + std::to_string(mesh.uvs.rows()) + " UVs for " +
                                std::to_string(n) + " vertices");
  std::vector<char> seen(n, 0);
  for (int f : mesh.features) {
    if (f < 0 || f >= n)
      throw std::invalid_argument(what + ": feature vertex " + std::to_string(f) + " out of range");
    if (seen[f])
      throw std::invalid_argument(what + ": feature vertex " + std::to_string(f) + " listed twice");
    seen[f] = 1;
  }
}

namespace {

// Quantized position key for welding and hashing.
struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey&) const = default;
};
struct CellHash {
  size_t operator()(const CellKey& k) const {
    std::uint64_t h = 1469598103934665603ull;
    for (std::int64_t c : {k.x, k.y, k.z}) h = (h ^ static_cast<std::uint64_t>(c)) * 1099511628211ull;
    return static_cast<size_t>(h);
  }
};

CellKey cell_of(const Eigen::Vector3d& p, double cell) {
  return {static_cast<std::int64_t>(std::floor(p.x() / cell)),
          static_cast<std::int64_t>(std::floor(p.y() / cell)),
          static_cast<std::int64_t>(std::floor(p.z() / cell))};
}

// Bit-equal positions (tolerance 0); +0 and -0 hash alike, as they compare equal.
struct ExactHash {
  size_t operator()(const Eigen::Vector3d& p) const {
    size_t h = 0;
    for (int k = 0; k < 3; ++k) {
      const double v = p[k] == 0.0 ? 0.0 : p[k];
      std::uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      h ^= std::hash<std::uint64_t>()(bits) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    }
    return h;
  }
};

}  // namespace

std::vector<int> weld_map(const Points& positions, double tolerance) {
  if (!(tolerance >= 0))
    throw std::invalid_argument("weld tolerance must be >= 0, got " + std::to_string(tolerance));
  const int n = static_cast<int>(positions.rows());
  std::vector<int> map(n);
  if (tolerance == 0) {
    std::unordered_map<Eigen::Vector3d, int, ExactHash> first_at;
    first_at.reserve(size_t(n));
    for (int v = 0; v < n; ++v)
      map[v] = first_at.emplace(Eigen::Vector3d(positions.row(v).transpose()), v).first->second;
    return map;
  }
  const double eps = std::max(tolerance * bounding_box(positions).diagonal(), 1e-300);
  // Hash grid with cell = eps; a vertex matches an earlier representative within eps in the 27
  // neighbouring cells.
  std::unordered_map<CellKey, std::vector<int>, CellHash> grid;
  for (int v = 0; v < n; ++v) {
    Eigen::Vector3d p = positions.row(v);
    CellKey c = cell_of(p, eps);
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx)
      for (int dy = -1; dy <= 1 && found < 0; ++dy)
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          auto it = grid.find({c.x + dx, c.y + dy, c.z + dz});
          if (it == grid.end()) continue;
          for (int w : it->second)
            if ((positions.row(w) - p.transpose()).norm() <= eps) {
              found = w;
              break;
            }
        }
    if (found < 0) {
      found = v;
      grid[c].push_back(v);
    }
    map[v] = found;
  }
  return map;
}

Mesh weld(const Mesh& mesh, double tolerance, std::vector<int>* old_to_new) {
  const int n = mesh.vertex_count();
  const std::vector<int> representative = weld_map(mesh.positions, tolerance);
  std::vector<int> map(n);
  std::vector<int> kept;
  for (int v = 0; v < n; ++v) {
    if (representative[v] == v) {
      map[v] = static_cast<int>(kept.size());
      kept.push_back(v);
    } else {
      map[v] = map[representative[v]];
    }
  }
  Mesh out;
  out.positions.resize(static_cast<Eigen::Index>(kept.size()), 3);
  if (mesh.has_uvs()) out.uvs.resize(static_cast<Eigen::Index>(kept.size()), 2);
  for (size_t i = 0; i < kept.size(); ++i) {
    out.positions.row(static_cast<Eigen::Index>(i)) = mesh.positions.row(kept[i]);
    if (mesh.has_uvs()) out.uvs.row(static_cast<Eigen::Index>(i)) = mesh.uvs.row(kept[i]);
  }
  std::vector<Eigen::Vector3i> tris;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    Eigen::Vector3i f(map[mesh.triangles(t, 0)], map[mesh.triangles(t, 1)], map[mesh.triangles(t, 2)]);
    if (f[0] != f[1] && f[1] != f[2] && f[0] != f[2]) tris.push_back(f);
  }
  out.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t t = 0; t < tris.size(); ++t)
    out.triangles.row(static_cast<Eigen::Index>(t)) = tris[t].transpose();
  for (int f : mesh.features) {
    int w = map[f];
    if (std::find(out.features.begin(), out.features.end(), w) == out.features.end())
      out.features.push_back(w);
  }
  if (old_to_new) *old_to_new = std::move(map);
  return out;
}

std::vector<int> connected_components(const Mesh& mesh, int* count) {
  const int n = mesh.vertex_count();
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (int t = 0; t < mesh.triangle_count(); ++t)
    for (int k = 1; k < 3; ++k) {
      int a = find(mesh.triangles(t, 0)), b = find(mesh.triangles(t, k));
      if (a != b) parent[a] = b;
    }
  // Number components by triangle count, largest first (ties by lowest root for determinism).
  std::unordered_map<int, long> tri_count;
  for (int v = 0; v < n; ++v) tri_count[find(v)] += 0;
  for (int t = 0; t < mesh.triangle_count(); ++t) ++tri_count[find(mesh.triangles(t, 0))];
  std::vector<std::pair<long, int>> order;
  for (auto& [root, c] : tri_count) order.emplace_back(-c, root);
  std::sort(order.begin(), order.end());
  std::unordered_map<int, int> id;
  for (size_t i = 0; i < order.size(); ++i) id[order[i].second] = static_cast<int>(i);
  std::vector<int> comp(n);
  for (int v = 0; v < n; ++v) comp[v] = id[find(v)];
  if (count) *count = static_cast<int>(order.size());
  return comp;
}

Mesh submesh(const Mesh& mesh, const std::vector<int>& vertices, std::vector<int>* new_to_old) {
  std::vector<int> old_to_new(mesh.vertex_count(), -1);
  for (size_t i = 0; i < vertices.size(); ++i) old_to_new[vertices[i]] = static_cast<int>(i);
  Mesh out;
  const auto m = static_cast<Eigen::Index>(vertices.size());
  out.positions.resize(m, 3);
  if (mesh.has_uvs()) out.uvs.resize(m, 2);
  for (Eigen::Index i = 0; i < m; ++i) {
    out.positions.row(i) = mesh.positions.row(vertices[i]);
    if (mesh.has_uvs()) out.uvs.row(i) = mesh.uvs.row(vertices[i]);
  }
  std::vector<Eigen::Vector3i> tris;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    Eigen::Vector3i f(old_to_new[mesh.triangles(t, 0)], old_to_new[mesh.triangles(t, 1)],
                      old_to_new[mesh.triangles(t, 2)]);
    if (f.minCoeff() >= 0) tris.push_back(f);
  }
  out.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t t = 0; t < tris.size(); ++t)
    out.triangles.row(static_cast<Eigen::Index>(t)) = tris[t].transpose();
  for (int f : mesh.features)
    if (old_to_new[f] >= 0) out.features.push_back(old_to_new[f]);
  if (new_to_old) *new_to_old = vertices;
  return out;
}

Points vertex_normals(const Points& positions, const Triangles& triangles) {
  Points normals = Points::Zero(positions.rows(), 3);
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    Eigen::Vector3d a = positions.row(triangles(t, 0)), b = positions.row(triangles(t, 1)),
                    c = positions.row(triangles(t, 2));
    Eigen::Vector3d n = (b - a).cross(c - a);  // length = 2 * area: area weighting
    for (int k = 0; k < 3; ++k) normals.row(triangles(t, k)) += n.transpose();
  }
  for (Eigen::Index v = 0; v < normals.rows(); ++v) {
    double len = normals.row(v).norm();
    if (len > 0) normals.row(v) /= len;
  }
  return normals;
}

Eigen::VectorXd triangle_areas(const Points& positions, const Triangles& triangles) {
  Eigen::VectorXd areas(triangles.rows());
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    Eigen::Vector3d a = positions.row(triangles(t, 0)), b = positions.row(triangles(t, 1)),
                    c = positions.row(triangles(t, 2));
    areas[t] = 0.5 * (b - a).cross(c - a).norm();
  }
  return areas;
}

std::string position_hash(const Points& positions) {
  const double q = 1e-5 * std::max(bounding_box(positions).diagonal(), 1e-12);
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](std::uint64_t x) { h = (h ^ x) * 1099511628211ull; };
  mix(static_cast<std::uint64_t>(positions.rows()));
  for (Eigen::Index v = 0; v < positions.rows(); ++v)
    for (int k = 0; k < 3; ++k) mix(static_cast<std::uint64_t>(std::llround(positions(v, k) / q)));
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace toonface
