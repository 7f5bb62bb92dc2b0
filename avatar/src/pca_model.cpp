// PCA head model: built with the Gram-matrix trick (heads << coordinates), saved as plain binary.
#include <avatar/pca_model.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace toonface {

double PcaModel::kept_fraction(int k) const {
  if (total_variance <= 0.0) return 1.0;
  k = std::min(k, mode_count());
  return variances.head(k).sum() / total_variance;
}

PcaModel build_pca(const std::vector<Points>& heads, double kept_variance, int max_modes) {
  if (heads.size() < 2)
    throw std::invalid_argument("PCA needs at least 2 heads, got " + std::to_string(heads.size()));
  if (!(kept_variance > 0.0 && kept_variance <= 1.0))
    throw std::invalid_argument("kept variance must be in (0, 1], got " + std::to_string(kept_variance));
  const Eigen::Index n = heads[0].rows();
  const Eigen::Index h = static_cast<Eigen::Index>(heads.size());
  for (size_t i = 0; i < heads.size(); ++i) {
    if (heads[i].rows() != n)
      throw std::invalid_argument("head " + std::to_string(i) + " has " + std::to_string(heads[i].rows()) +
                                  " vertices, head 0 has " + std::to_string(n) + ": PCA needs one topology");
    if (!heads[i].allFinite())
      throw std::invalid_argument("head " + std::to_string(i) + " has a non-finite coordinate");
  }
  // Rows of X: centred heads, flattened (Points is row-major, so the data is x0 y0 z0 x1 ...).
  Eigen::MatrixXd X(h, 3 * n);
  for (Eigen::Index i = 0; i < h; ++i)
    X.row(i) = Eigen::Map<const Eigen::RowVectorXd>(heads[i].data(), 3 * n);
  PcaModel model;
  model.mean = X.colwise().mean().transpose();
  X.rowwise() -= model.mean.transpose();
  // Covariance eigenvalues = those of the Gram matrix X X^T / (h - 1); eigenvectors map back by X^T.
  Eigen::MatrixXd gram = (X * X.transpose()) / static_cast<double>(h - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gram);
  const Eigen::VectorXd values = eig.eigenvalues().reverse().cwiseMax(0.0);
  const Eigen::MatrixXd vectors = eig.eigenvectors().rowwise().reverse();
  model.total_variance = values.sum();
  model.training_heads = static_cast<int>(h);
  int k = 0;
  double kept = 0.0;
  const int limit =
      max_modes > 0 ? std::min<int>(max_modes, static_cast<int>(h - 1)) : static_cast<int>(h - 1);
  // The fewest modes reaching the kept fraction; modes with (numerically) zero variance are never kept.
  const double target = kept_variance * model.total_variance * (1.0 - 1e-12);
  while (k < limit && values[k] > 1e-12 * model.total_variance && kept < target) {
    kept += values[k];
    ++k;
  }
  model.variances = values.head(k);
  model.modes.resize(3 * n, k);
  for (int j = 0; j < k; ++j) {
    Eigen::VectorXd e = X.transpose() * vectors.col(j);
    model.modes.col(j) = e / e.norm();
  }
  return model;
}

PcaModel pca_from_identity_space(const Points& base, const std::vector<Points>& deltas, double kept_variance,
                                 int max_modes) {
  if (deltas.empty()) throw std::invalid_argument("identity space has no modes");
  if (!(kept_variance > 0.0 && kept_variance <= 1.0))
    throw std::invalid_argument("kept variance must be in (0, 1], got " + std::to_string(kept_variance));
  const Eigen::Index n = base.rows();
  const Eigen::Index h = static_cast<Eigen::Index>(deltas.size());
  Eigen::MatrixXd d(3 * n, h);
  for (Eigen::Index i = 0; i < h; ++i) {
    if (deltas[i].rows() != n)
      throw std::invalid_argument("identity mode " + std::to_string(i) + " has " +
                                  std::to_string(deltas[i].rows()) + " vertices, the base " +
                                  std::to_string(n));
    d.col(i) = Eigen::Map<const Eigen::VectorXd>(deltas[i].data(), 3 * n);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(d.transpose() * d);
  const Eigen::VectorXd values = eig.eigenvalues().reverse().cwiseMax(0.0);
  const Eigen::MatrixXd vectors = eig.eigenvectors().rowwise().reverse();
  PcaModel model;
  model.mean = Eigen::Map<const Eigen::VectorXd>(base.data(), 3 * n);
  model.total_variance = values.sum();
  const int limit = max_modes > 0 ? std::min<int>(max_modes, static_cast<int>(h)) : static_cast<int>(h);
  const double target = kept_variance * model.total_variance * (1.0 - 1e-12);
  int k = 0;
  double kept = 0.0;
  while (k < limit && values[k] > 1e-12 * model.total_variance && kept < target) kept += values[k++];
  model.variances = values.head(k);
  model.modes.resize(3 * n, k);
  for (int j = 0; j < k; ++j) {
    Eigen::VectorXd e = d * vectors.col(j);
    model.modes.col(j) = e / e.norm();
  }
  return model;
}

Points reconstruct(const PcaModel& model, const Eigen::VectorXd& coefficients) {
  if (coefficients.size() > model.mode_count())
    throw std::invalid_argument("PCA model has " + std::to_string(model.mode_count()) + " modes, got " +
                                std::to_string(coefficients.size()) + " coefficients");
  Eigen::VectorXd flat = model.mean + model.modes.leftCols(coefficients.size()) * coefficients;
  Points out(model.vertex_count(), 3);
  Eigen::Map<Eigen::VectorXd>(out.data(), flat.size()) = flat;
  return out;
}

Eigen::VectorXd project(const PcaModel& model, const Points& head) {
  if (head.rows() != model.vertex_count())
    throw std::invalid_argument("head has " + std::to_string(head.rows()) + " vertices, the PCA model " +
                                std::to_string(model.vertex_count()));
  return model.modes.transpose() * (Eigen::Map<const Eigen::VectorXd>(head.data(), head.size()) - model.mean);
}

namespace {

constexpr char kMagic[8] = {'T', 'F', 'P', 'C', 'A', '1', '\0', '\0'};
constexpr std::uint32_t kVersion = 1;

struct Header {
  std::uint32_t version, vertices, modes, triangles, landmarks, heads;
  double total_variance;
};

template <class T>
void put(std::ofstream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}

}  // namespace

void save_pca(const PcaModel& model, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error("cannot write PCA model '" + path + "'");
  out.write(kMagic, 8);
  put(out, kVersion);
  put(out, static_cast<std::uint32_t>(model.vertex_count()));
  put(out, static_cast<std::uint32_t>(model.mode_count()));
  put(out, static_cast<std::uint32_t>(model.triangles.rows()));
  put(out, static_cast<std::uint32_t>(model.landmarks.size()));
  put(out, static_cast<std::uint32_t>(model.training_heads));
  put(out, model.total_variance);
  out.write(reinterpret_cast<const char*>(model.mean.data()),
            static_cast<std::streamsize>(model.mean.size() * 8));
  out.write(reinterpret_cast<const char*>(model.variances.data()),
            static_cast<std::streamsize>(model.variances.size() * 8));
  out.write(reinterpret_cast<const char*>(model.modes.data()),
            static_cast<std::streamsize>(model.modes.size() * 8));
  out.write(reinterpret_cast<const char*>(model.triangles.data()),
            static_cast<std::streamsize>(model.triangles.size() * 4));
  for (int l : model.landmarks) put(out, static_cast<std::int32_t>(l));
  if (!out) throw std::runtime_error("failed writing PCA model '" + path + "'");
}

PcaModel load_pca(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error("cannot open PCA model '" + path + "'");
  const std::uint64_t size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  auto fail = [&](const std::string& why) { return std::runtime_error("PCA model '" + path + "': " + why); };
  char magic[8];
  const std::uint64_t header_bytes = 8 + 6 * 4 + 8;
  if (size < header_bytes) throw fail("truncated header (" + std::to_string(size) + " bytes)");
  in.read(magic, 8);
  if (std::memcmp(magic, kMagic, 8) != 0) throw fail("not a toonface PCA model (wrong magic)");
  std::uint32_t u[6];
  in.read(reinterpret_cast<char*>(u), sizeof u);
  double total = 0;
  in.read(reinterpret_cast<char*>(&total), 8);
  if (u[0] != kVersion) throw fail("unsupported version " + std::to_string(u[0]));
  const std::uint64_t n = u[1], k = u[2], m = u[3], l = u[4];
  if (n == 0 || n > 10'000'000 || k > 3 * n || m > 50'000'000 || l > n)
    throw fail("implausible counts (vertices " + std::to_string(n) + ", modes " + std::to_string(k) + ")");
  const std::uint64_t expected = header_bytes + 8 * (3 * n + k + 3 * n * k) + 4 * (3 * m + l);
  if (size < expected)
    throw fail("truncated: " + std::to_string(size) + " bytes, expected " + std::to_string(expected));
  if (size > expected)
    throw fail("trailing bytes: " + std::to_string(size) + ", expected " + std::to_string(expected));
  PcaModel model;
  model.total_variance = total;
  model.training_heads = static_cast<int>(u[5]);
  model.mean.resize(static_cast<Eigen::Index>(3 * n));
  model.variances.resize(static_cast<Eigen::Index>(k));
  model.modes.resize(static_cast<Eigen::Index>(3 * n), static_cast<Eigen::Index>(k));
  model.triangles.resize(static_cast<Eigen::Index>(m), 3);
  model.landmarks.resize(l);
  in.read(reinterpret_cast<char*>(model.mean.data()), static_cast<std::streamsize>(8 * 3 * n));
  in.read(reinterpret_cast<char*>(model.variances.data()), static_cast<std::streamsize>(8 * k));
  in.read(reinterpret_cast<char*>(model.modes.data()), static_cast<std::streamsize>(8 * 3 * n * k));
  in.read(reinterpret_cast<char*>(model.triangles.data()), static_cast<std::streamsize>(4 * 3 * m));
  in.read(reinterpret_cast<char*>(model.landmarks.data()), static_cast<std::streamsize>(4 * l));
  if (!in) throw fail("read error");
  if (!model.mean.allFinite() || !model.variances.allFinite() || !model.modes.allFinite() ||
      !std::isfinite(total))
    throw fail("non-finite numbers");
  if (m > 0 && (model.triangles.minCoeff() < 0 || model.triangles.maxCoeff() >= static_cast<int>(n)))
    throw fail("triangle index out of range");
  for (int v : model.landmarks)
    if (v < 0 || v >= static_cast<int>(n))
      throw fail("landmark index " + std::to_string(v) + " out of range");
  return model;
}

}  // namespace toonface
