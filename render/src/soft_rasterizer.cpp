// RigRenderer's CPU back end, vertex stage and rasterization: vertices transformed once, triangles
// rasterized with fixed-point edge functions (8 sub-pixel bits, top-left rule) into a depth +
// triangle-ID buffer; then soft_shading.cpp shades each visible pixel once with the toon ramp of
// toon_shaders.h's fragment shader.
#include "soft_rasterizer.h"

#include "small_triangles.h"

#include <algorithm>
#include <stdexcept>
#include <thread>
#include <type_traits>

namespace toonface {

namespace {

constexpr int kSubBits = 8;  // sub-pixel precision, as llvmpipe's
constexpr float kSub = float(1 << kSubBits);
constexpr float kMaxCoord = float(1 << 20);  // window coordinates clamped to +-2^20 px (int64 safe)

// Rounds to the nearest fixed-point value (ties away from zero) without a libm call.
std::int64_t to_fixed(float v) { return static_cast<std::int64_t>(v * kSub + (v >= 0 ? 0.5f : -0.5f)); }

// Opaque fragments: LESS against the buffer; z < 0 is in front of the near plane.
struct OpaqueFragment {
  bool operator()(int px, float z, float* depth, std::int32_t* ids, std::int32_t id, int) const {
    if (!(z < depth[px] && z >= 0.f)) return false;
    depth[px] = z;
    ids[px] = id;
    return true;
  }
};

// Rows are padded by this many pixels so that four-pixel loads and stores never leave the row.
constexpr int kRowPadding = 4;

}  // namespace

SoftRasterizer::SoftRasterizer(const BackEndMesh& mesh, int width, int height, int threads)
    : mesh_(mesh), width_(width), height_(height) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("SoftRasterizer: size must be positive");
  if (threads < 1) throw std::invalid_argument("SoftRasterizer: needs at least one thread");
  // Horizontal bands of equal height, one per thread (at least 16 rows each).
  const int bands = std::max(1, std::min(threads, height / 16));
  bands_.resize(size_t(bands));
  for (int k = 0; k < bands; ++k)
    bands_[size_t(k)].y0 = height * k / bands, bands_[size_t(k)].y1 = height * (k + 1) / bands;
  depth_ = cv::Mat(height, width + kRowPadding, CV_32F, cv::Scalar(1.f)).colRange(0, width);
  ids_ = cv::Mat(height, width + kRowPadding, CV_32S, cv::Scalar(0)).colRange(0, width);
  if (mesh.materials.empty()) throw std::invalid_argument("SoftRasterizer: the mesh has no material");
  triangles_ = mesh.triangles.data();
  triangle_piece_.resize(size_t(mesh.triangles.rows()));
  triangle_material_.resize(size_t(mesh.triangles.rows()));
  vertex_texture_.assign(size_t(mesh.vertex_count), -1);
  for (int k = 0; k < mesh.piece_count(); ++k) {
    const int first = mesh.piece_first[size_t(k)], last = mesh.piece_first[size_t(k) + 1];
    const int material = mesh.material_of_piece(k);
    if (material < 0 || material >= int(mesh.materials.size()))
      throw std::invalid_argument("SoftRasterizer: piece material out of range");
    std::fill(triangle_piece_.begin() + first, triangle_piece_.begin() + last, k);
    std::fill(triangle_material_.begin() + first, triangle_material_.begin() + last, material);
    const int texture = mesh.materials[size_t(material)].texture;
    for (int t = first; t < last; ++t)
      for (int i = 0; i < 3; ++i) vertex_texture_[size_t(mesh.triangles(t, i))] = texture;
  }
  // Each piece's vertices, once each (a vertex shared by two pieces is listed in both).
  std::vector<int> seen(size_t(mesh.vertex_count), -1);
  piece_vertex_first_.push_back(0);
  for (int k = 0; k < mesh.piece_count(); ++k) {
    for (int t = mesh.piece_first[size_t(k)]; t < mesh.piece_first[size_t(k) + 1]; ++t)
      for (int i = 0; i < 3; ++i) {
        const int v = mesh.triangles(t, i);
        if (seen[size_t(v)] != k) seen[size_t(v)] = k, piece_vertices_.push_back(v);
      }
    piece_vertex_first_.push_back(static_cast<int>(piece_vertices_.size()));
  }
  for (const BackEndMaterial& m : mesh.materials) {
    TriangleFlags f;
    f.blend = m.alpha_mode == AlphaMode::blend;
    f.mask = m.alpha_mode == AlphaMode::mask && m.texture >= 0;
    f.double_sided = m.double_sided;
    any_flags_ = any_flags_ || f.blend || f.mask || f.double_sided;
    material_flags_.push_back(f);
  }
  set_textures(mesh.textures);
  if (!mesh.uvs.empty()) set_texel_uvs(mesh.uvs);
}

void SoftRasterizer::set_vertices(const PointsF& positions, const PointsF& normals) {
  positions_ = positions.data();
  normals_ = normals.data();
}

void SoftRasterizer::set_uvs(const std::vector<float>& uvs) {
  if (uvs.size() != 2 * size_t(mesh_.vertex_count))
    throw std::invalid_argument("SoftRasterizer: set_uvs needs 2 per vertex");
  set_texel_uvs(uvs);
}

void SoftRasterizer::draw(const Eigen::Matrix4f& model_view, const Eigen::Matrix4f& projection,
                          const std::vector<TriangleRun>& runs, const ToonShading& shading) {
  begin(model_view, projection, shading.light, runs);
  image_ = cv::Mat();  // a new image per frame: the last one may still be in use
  finish(&image_, shading);
}

cv::Mat SoftRasterizer::read_color() { return std::move(image_); }

std::vector<int> SoftRasterizer::count_piece_pixels(const Eigen::Matrix4f& model_view,
                                                    const Eigen::Matrix4f& projection) {
  begin(model_view, projection, Eigen::Vector3f::UnitZ(), {{0, static_cast<int>(mesh_.triangles.rows())}});
  finish(nullptr, {});
  std::vector<int> counts(size_t(mesh_.piece_count()), 0);
  for (int y = 0; y < height_; ++y)
    for (const std::int32_t *p = ids_.ptr<std::int32_t>(y), *end = p + width_; p != end; ++p)
      if (*p > 0) ++counts[size_t(triangle_piece_[size_t(*p - 1)])];
  return counts;
}

void SoftRasterizer::begin(const Eigen::Matrix4f& model_view, const Eigen::Matrix4f& projection,
                           const Eigen::Vector3f& light, const std::vector<TriangleRun>& runs) {
  for (Band& band : bands_) {
    if (band.max_x >= band.min_x && band.max_y >= band.min_y) {  // only what the last frame drew is dirty
      const cv::Rect drawn(band.min_x, band.min_y, band.max_x - band.min_x + 1, band.max_y - band.min_y + 1);
      depth_(drawn).setTo(1.f);
      ids_(drawn).setTo(0);
    }
    band.min_x = width_, band.min_y = height_, band.max_x = -1, band.max_y = -1;
  }
  ranges_.clear();
  ++frame_;
  clip_.resize(size_t(mesh_.vertex_count));
  const Eigen::Matrix3f rotation = model_view.topLeftCorner<3, 3>();
  auto transform = [&](int v) {
    const float* in = positions_ + 3 * size_t(v);
    const float* normal = normals_ + 3 * size_t(v);
    const Eigen::Vector4f view4 = model_view * Eigen::Vector4f(in[0], in[1], in[2], 1.f);
    const Eigen::Vector4f c = projection * view4;
    const Eigen::Vector3f view = view4.head<3>();
    const Eigen::Vector3f n = rotation * Eigen::Vector3f(normal[0], normal[1], normal[2]);
    Clip& out = clip_[size_t(v)];
    out.x = c.x(), out.y = c.y(), out.z = c.z(), out.w = c.w();
    out.nx = n.x(), out.ny = n.y(), out.nz = n.z();
    out.vx = view.x(), out.vy = view.y(), out.vz = view.z();
    // The lighting terms at the vertex (unit normals in): the shading pass takes fwidth from their
    // slopes instead of differentiating the per-pixel normalizations.
    const Eigen::Vector3f to_eye = (-view).normalized();
    out.ndl = n.dot(light), out.ndh = n.dot((light + to_eye).normalized()), out.ndv = n.dot(to_eye);
    if (c.w() > 0) {
      const float inv = 1.f / c.w();
      out.sx = std::clamp((c.x() * inv * 0.5f + 0.5f) * width_, -kMaxCoord, kMaxCoord);
      out.sy = std::clamp((c.y() * inv * 0.5f + 0.5f) * height_, -kMaxCoord, kMaxCoord);
      out.sz = c.z() * inv * 0.5f + 0.5f;
    } else {
      out.sx = out.sy = out.sz = 0;
    }
  };
  // Only the drawn pieces' vertices (hidden teeth and tongue are half of a head's).
  for (const TriangleRun& run : runs) {
    if (run.count <= 0) continue;
    queue(run.first, run.count);
    const int last_piece = triangle_piece_[size_t(run.first + run.count - 1)];
    for (int k = triangle_piece_[size_t(run.first)]; k <= last_piece; ++k)
      for (int i = piece_vertex_first_[size_t(k)]; i < piece_vertex_first_[size_t(k) + 1]; ++i)
        transform(piece_vertices_[size_t(i)]);
  }
}

void SoftRasterizer::queue(int first, int count) {
  ranges_.emplace_back(first, count);
  for (Band& band : bands_)
    if (band.planes.size() < size_t(first + count)) {
      band.planes.resize(size_t(first + count));
      band.plane_frame.resize(size_t(first + count), 0);
    }
}

template <typename Fragment>
inline void SoftRasterizer::draw_triangle(int t, bool cull_back, Band& band, Fragment fragment) {
  const int id = t + 1;
  const int* tri = triangles_ + 3 * size_t(t);
  const Clip* v[3] = {&clip_[size_t(tri[0])], &clip_[size_t(tri[1])], &clip_[size_t(tri[2])]};
  const bool inside = v[0]->z >= -v[0]->w && v[1]->z >= -v[1]->w && v[2]->z >= -v[2]->w;
  if (inside) {
    // Outside this band's rows (pixel centres at +0.5; one pixel of slack for rounding): skip.
    const float lo = std::min({v[0]->sy, v[1]->sy, v[2]->sy}), hi = std::max({v[0]->sy, v[1]->sy, v[2]->sy});
    if (hi < float(band.y0) - 1.f || lo > float(band.y1) + 1.f) return;
    const float x[3] = {v[0]->sx, v[1]->sx, v[2]->sx}, y[3] = {v[0]->sy, v[1]->sy, v[2]->sy};
    // A clear back face (float area well above its rounding error; near 0 the fixed-point test decides).
    if (cull_back && (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]) > 1.f / 64) return;
    const float z[3] = {v[0]->sz, v[1]->sz, v[2]->sz};
    raster_triangle(x, y, z, id, cull_back, band, fragment);
  } else {
    const Clip in[3] = {*v[0], *v[1], *v[2]};
    draw_clipped(in, id, cull_back, band, fragment);
  }
}

void SoftRasterizer::raster_band(Band& band) {
  // Masked fragments: as opaque, if the material's alpha there reaches its cutoff.
  const float sx = 2.f / width_, sy = 2.f / height_;
  auto masked = [&](int px, float z, float* depth, std::int32_t* ids, std::int32_t id, int py) {
    if (!(z < depth[px] && z >= 0.f)) return false;
    const Planes& p = band.planes[size_t(id - 1)];
    float texel[4];
    if (!surface_texel(id - 1, p, (px + 0.5f) * sx - 1.f, (py + 0.5f) * sy - 1.f, texel)) return false;
    const BackEndMaterial& m = mesh_.materials[size_t(triangle_material_[size_t(id - 1)])];
    if (m.base_color[3] * texel[3] < m.alpha_cutoff) return false;
    depth[px] = z;
    ids[px] = id;
    return true;
  };
  for (const auto& [first, count] : ranges_)
    for (int t = first; t < first + count; ++t) {
      const OpaqueFragment opaque;
      if (!any_flags_) {
        draw_triangle(t, true, band, opaque);
        continue;
      }
      const TriangleFlags& f = material_flags_[size_t(triangle_material_[size_t(t)])];
      if (f.blend) continue;  // drawn by blend_band()
      if (f.mask) {
        if (band.plane_frame[size_t(t)] != frame_) setup_planes(t, band);
        draw_triangle(t, !f.double_sided, band, masked);
      } else {
        draw_triangle(t, !f.double_sided, band, opaque);
      }
    }
}

void SoftRasterizer::blend_band(cv::Mat& bgr, const ToonShading& shading, Band& band) {
  // Back to front, each fragment in front of what is drawn shaded and blended over it (no depth write).
  auto blended = [&](int px, float z, float* depth, std::int32_t*, std::int32_t id, int py) {
    if (!(z < depth[px] && z >= 0.f)) return false;
    float rgba[4];
    if (!shade_pixel(id - 1, band.planes[size_t(id - 1)], px, py, shading, rgba)) return false;
    cv::Vec3b& out = bgr.at<cv::Vec3b>(py, px);
    const float a = std::clamp(rgba[3], 0.f, 1.f);
    for (int c = 0; c < 3; ++c)
      out[2 - c] = static_cast<std::uint8_t>(
          std::clamp(rgba[c] * a * 255.f + out[2 - c] * (1.f - a) + 0.5f, 0.f, 255.f));
    return true;
  };
  for (const auto& [depth, t] : blended_) {
    if (band.plane_frame[size_t(t)] != frame_) setup_planes(t, band);
    draw_triangle(t, !material_flags_[size_t(triangle_material_[size_t(t)])].double_sided, band, blended);
  }
}

void SoftRasterizer::finish(cv::Mat* bgr, const ToonShading& shading) {
  if (bgr) {
    bgr->create(height_, width_, CV_8UC3);
    bgr->setTo(cv::Scalar(shading.background[0], shading.background[1], shading.background[2]));
  }
  // The blended triangles, far first (view depth of their centre: -z grows away from the camera).
  blended_.clear();
  if (bgr && any_flags_)
    for (const auto& [first, count] : ranges_)
      for (int t = first; t < first + count; ++t)
        if (material_flags_[size_t(triangle_material_[size_t(t)])].blend) {
          const int* tri = triangles_ + 3 * size_t(t);
          const float z = clip_[size_t(tri[0])].vz + clip_[size_t(tri[1])].vz + clip_[size_t(tri[2])].vz;
          blended_.emplace_back(z, t);
        }
  if (!blended_.empty())
    std::stable_sort(blended_.begin(), blended_.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
  auto run = [&](Band& band) {
    raster_band(band);
    if (bgr) shade_band(*bgr, shading, band);
    if (bgr && !blended_.empty()) blend_band(*bgr, shading, band);
  };
  // The bands touch disjoint rows (depth, ids, image) and their own plane caches.
  std::vector<std::thread> workers;
  for (size_t k = 1; k < bands_.size(); ++k) workers.emplace_back(run, std::ref(bands_[k]));
  run(bands_[0]);
  for (std::thread& worker : workers) worker.join();
}

template <typename Fragment>
void SoftRasterizer::draw_clipped(const Clip* in, int id, bool cull_back, Band& band, Fragment fragment) {
  // Near plane (z >= -w) in clip space; the polygon (up to 4 vertices) goes out as a fan.
  float px[4], py[4], pz[4], pw[4];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const Clip& a = in[i];
    const Clip& b = in[(i + 1) % 3];
    const float da = a.z + a.w, db = b.z + b.w;
    if (da >= 0) px[n] = a.x, py[n] = a.y, pz[n] = a.z, pw[n] = a.w, ++n;
    if ((da >= 0) != (db >= 0)) {
      const float s = da / (da - db);
      px[n] = a.x + s * (b.x - a.x), py[n] = a.y + s * (b.y - a.y), pz[n] = a.z + s * (b.z - a.z);
      pw[n] = a.w + s * (b.w - a.w);
      ++n;
    }
  }
  if (n < 3) return;
  float sx[4], sy[4], sz[4];
  for (int i = 0; i < n; ++i) {
    if (!(pw[i] > 0)) return;  // degenerate (near plane through the eye): nothing sensible to draw
    const float inv = 1.f / pw[i];
    sx[i] = std::clamp((px[i] * inv * 0.5f + 0.5f) * width_, -kMaxCoord, kMaxCoord);
    sy[i] = std::clamp((py[i] * inv * 0.5f + 0.5f) * height_, -kMaxCoord, kMaxCoord);
    sz[i] = pz[i] * inv * 0.5f + 0.5f;
  }
  for (int i = 1; i + 1 < n; ++i) {
    const float x[3] = {sx[0], sx[i], sx[i + 1]}, y[3] = {sy[0], sy[i], sy[i + 1]};
    const float z[3] = {sz[0], sz[i], sz[i + 1]};
    raster_triangle(x, y, z, id, cull_back, band, fragment);
  }
}

template <typename Fragment>
void SoftRasterizer::raster_triangle(const float* fx, const float* fy, const float* fz, int id,
                                     bool cull_back, Band& band, Fragment fragment) {
  std::int64_t X[3], Y[3];
  for (int i = 0; i < 3; ++i) {
    X[i] = to_fixed(fx[i]);
    Y[i] = to_fixed(fy[i]);
  }
  std::int64_t area = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0]);
  // Front faces are clockwise in window coordinates (glFrontFace(GL_CW)): negative area. Back faces
  // (unless drawn) and degenerate triangles are culled; the rest are ordered counter-clockwise.
  if (area == 0 || (area > 0 && cull_back)) return;
  int order[3] = {0, 2, 1};
  if (area > 0)
    order[1] = 1, order[2] = 2;
  else
    area = -area;
  const std::int64_t x0 = X[order[0]], y0 = Y[order[0]], x1 = X[order[1]], y1 = Y[order[1]];
  const std::int64_t x2 = X[order[2]], y2 = Y[order[2]];
  const float z0 = fz[order[0]], z1 = fz[order[1]], z2 = fz[order[2]];

  // Pixel bounds (centres at +0.5) clamped to the viewport.
  const std::int64_t half = 1 << (kSubBits - 1);
  auto first_pixel = [&](std::int64_t lo) {  // smallest p with p * sub + half >= lo
    return static_cast<int>((lo - half + (1 << kSubBits) - 1) >> kSubBits);
  };
  auto last_pixel = [&](std::int64_t hi) { return static_cast<int>((hi - half) >> kSubBits); };
  const int bx0 = std::max(0, first_pixel(std::min({x0, x1, x2})));
  const int bx1 = std::min(width_ - 1, last_pixel(std::max({x0, x1, x2})));
  const int by0 = std::max(band.y0, first_pixel(std::min({y0, y1, y2})));
  const int by1 = std::min(band.y1 - 1, last_pixel(std::max({y0, y1, y2})));
  if (bx0 > bx1 || by0 > by1) return;

  // Edge functions E_ab(p) = (b - a) x (p - a), >= 0 inside; ties go to edges with dy > 0 or
  // (dy == 0, dx < 0), so a shared edge belongs to exactly one of its two triangles.
  struct Edge {
    std::int64_t dx, dy, value;  // value at the first pixel of the current row
    std::int64_t bias;
  };
  auto make_edge = [&](std::int64_t ax, std::int64_t ay, std::int64_t cx, std::int64_t cy) {
    Edge e;
    e.dx = cx - ax;
    e.dy = cy - ay;
    const std::int64_t px = std::int64_t(bx0) * (1 << kSubBits) + half,
                       py = std::int64_t(by0) * (1 << kSubBits) + half;
    e.value = e.dx * (py - ay) - e.dy * (px - ax);
    const bool owner = e.dy > 0 || (e.dy == 0 && e.dx < 0);
    e.bias = owner ? 0 : -1;
    return e;
  };
  Edge e12 = make_edge(x1, y1, x2, y2), e20 = make_edge(x2, y2, x0, y0), e01 = make_edge(x0, y0, x1, y1);
  const std::int64_t step = 1 << kSubBits;

  // Depth plane z(x, y) = z0 + l1 (z1 - z0) + l2 (z2 - z0) with screen-space barycentrics l.
  const double inv_area = 1.0 / double(area);
  const double dzdx = (-(double(e20.dy) * (z1 - z0)) - double(e01.dy) * (z2 - z0)) * inv_area * step;
  const double dzdy = ((double(e20.dx) * (z1 - z0)) + double(e01.dx) * (z2 - z0)) * inv_area * step;
  const double z_row0 = z0 + (double(e20.value) * (z1 - z0) + double(e01.value) * (z2 - z0)) * inv_area;

  bool any = false;
#if defined(__SSE2__)
  // Opaque triangles under 64 px in both directions (nearly all of a head's): several pixels at a time,
  // the edge functions in 32 bits (|values| < 2^30 at that size).
  const std::int64_t extent = 64 << kSubBits;
  if constexpr (std::is_same_v<Fragment, OpaqueFragment>)
    if (std::max({x0, x1, x2}) - std::min({x0, x1, x2}) < extent &&
        std::max({y0, y1, y2}) - std::min({y0, y1, y2}) < extent) {
      detail::SmallTriangle small;
      const Edge* edges[3] = {&e12, &e20, &e01};
      for (int k = 0; k < 3; ++k) {
        small.edge[k] = static_cast<std::int32_t>(edges[k]->value + edges[k]->bias);
        small.step_x[k] = static_cast<std::int32_t>(-edges[k]->dy * step);
        small.step_y[k] = static_cast<std::int32_t>(edges[k]->dx * step);
      }
      small.z = static_cast<float>(z_row0), small.dz_dx = static_cast<float>(dzdx);
      small.dz_dy = static_cast<float>(dzdy);
      small.x0 = bx0, small.x1 = bx1, small.y0 = by0, small.y1 = by1, small.id = id;
      const detail::DepthIdTarget target{depth_.ptr<float>(), ids_.ptr<std::int32_t>(), depth_.step1()};
      if (detail::raster_small_sse2(small, target)) {
        band.min_x = std::min(band.min_x, bx0), band.max_x = std::max(band.max_x, bx1);
        band.min_y = std::min(band.min_y, by0), band.max_y = std::max(band.max_y, by1);
      }
      return;
    }
#endif
  for (int py = by0; py <= by1; ++py) {
    std::int64_t w0 = e12.value + e12.bias, w1 = e20.value + e20.bias, w2 = e01.value + e01.bias;
    float* depth = depth_.ptr<float>(py);
    std::int32_t* ids = ids_.ptr<std::int32_t>(py);
    float z = static_cast<float>(z_row0 + (py - by0) * dzdy);
    const float step_z = static_cast<float>(dzdx);
    for (int px = bx0; px <= bx1; ++px, z += step_z) {
      if ((w0 | w1 | w2) >= 0 && fragment(px, z, depth, ids, id, py)) any = true;
      w0 -= e12.dy * step, w1 -= e20.dy * step, w2 -= e01.dy * step;
    }
    e12.value += e12.dx * step, e20.value += e20.dx * step, e01.value += e01.dx * step;
  }
  if (any) {
    band.min_x = std::min(band.min_x, bx0), band.max_x = std::max(band.max_x, bx1);
    band.min_y = std::min(band.min_y, by0), band.max_y = std::max(band.max_y, by1);
  }
}

}  // namespace toonface
