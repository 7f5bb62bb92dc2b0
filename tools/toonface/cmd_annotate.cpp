// toonface annotate: places the 68 iBUG landmarks on a mesh, reproducibly. The mesh is rendered
// from the front; the 68 points come either from dlib's detector and 68-point predictor run on the
// picture (human-looking heads) or, with --anchors, from a template shape warped by a thin-plate
// spline onto a few key points read off the picture (heads dlib cannot see: animals, plain heads).
// Each point is then cast back onto the mesh's shell and snapped to a distinct vertex.
#include <avatar/mesh_io.h>
#include <avatar/preview.h>

#include <tracking/dlib_tracker.h>
#include <tracking/face_detector.h>
#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "mesh_loading.h"

namespace toonface::cli {

namespace {

struct AnnotateArgs {
  std::string mesh;
  std::string output;
  std::string picture;
  std::vector<float> box;  // x y w h in picture pixels, when the detector finds no face
  int size = 640;
  std::string anchors;
  std::string template_file;
  std::string grid_picture;
  std::string write_points;
  bool labels = false;
};

/// 68 picture points, row k = (x, y) of iBUG point k.
using Points2 = Eigen::Matrix<double, 68, 2>;

cv::Mat to_bgr(const Image& im) {
  cv::Mat rgba(im.height, im.width, CV_8UC4, const_cast<std::uint8_t*>(im.rgba.data()));
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  return bgr;
}

/// Key points read off a front view: iBUG index -> (x, y) in pixels of a `size` picture.
struct AnchorFile {
  int size = 0;
  std::map<int, Eigen::Vector2d> points;
};

/// Reads an anchor file: `#` comments, one `size N` line, then lines `K X Y` (iBUG index, pixels).
AnchorFile read_anchors(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read anchor file '" + path + "'");
  AnchorFile out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (auto c = line.find('#'); c != std::string::npos) line.erase(c);
    std::istringstream s(line);
    std::string first;
    if (!(s >> first)) continue;
    const std::string where = "'" + path + "' line " + std::to_string(number);
    if (first == "size") {
      if (!(s >> out.size) || out.size < 16) throw std::runtime_error(where + ": expected `size N` (pixels)");
      continue;
    }
    int k = -1;
    double x = 0, y = 0;
    try {
      k = std::stoi(first);
    } catch (const std::exception&) {
      throw std::runtime_error(where + ": expected `K X Y` or `size N`, got '" + first + "'");
    }
    if (!(s >> x >> y) || !std::isfinite(x) || !std::isfinite(y))
      throw std::runtime_error(where + ": expected `K X Y` with finite pixel coordinates");
    if (k < 0 || k >= 68) throw std::runtime_error(where + ": landmark index " + first + " is not in 0..67");
    if (!out.points.emplace(k, Eigen::Vector2d(x, y)).second)
      throw std::runtime_error(where + ": landmark " + first + " is given twice");
  }
  if (out.size == 0) throw std::runtime_error("anchor file '" + path + "' has no `size N` line");
  if (out.points.size() < 3)
    throw std::runtime_error("anchor file '" + path + "' gives " + std::to_string(out.points.size()) +
                             " anchors; at least 3 (not on one line) are needed");
  return out;
}

/// Reads a 68-point template: 68 lines `X Y` (any frame; `#` comments).
Points2 read_template(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read template shape '" + path + "'");
  Points2 out;
  int k = 0;
  std::string line;
  while (std::getline(in, line)) {
    if (auto c = line.find('#'); c != std::string::npos) line.erase(c);
    std::istringstream s(line);
    double x, y;
    if (!(s >> x)) continue;
    if (!(s >> y) || k >= 68) throw std::runtime_error("template shape '" + path + "' is not 68 lines `X Y`");
    out.row(k++) << x, y;
  }
  if (k != 68)
    throw std::runtime_error("template shape '" + path + "' has " + std::to_string(k) + " points, not 68");
  return out;
}

/// A thin-plate spline in the plane that maps each source point exactly onto its target point and
/// is otherwise as smooth as possible (Bookstein 1989): an affine part plus r^2 log r kernels.
class ThinPlateSpline {
 public:
  /// \pre source and target have the same rows, at least 3 not on one line.
  /// \throw std::runtime_error if the points are degenerate (all on one line).
  ThinPlateSpline(const Eigen::MatrixX2d& source, const Eigen::MatrixX2d& target) : source_(source) {
    const Eigen::Index n = source.rows();
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 3, n + 3);
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n + 3, 2);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) A(i, j) = kernel((source.row(i) - source.row(j)).norm());
      A(i, n) = A(n, i) = 1;
      for (int d = 0; d < 2; ++d) A(i, n + 1 + d) = A(n + 1 + d, i) = source(i, d);
      b.row(i) = target.row(i);
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
    if (lu.rank() < n + 3)
      throw std::runtime_error("the anchors are degenerate (on one line?): no warp fits them");
    coefficients_ = lu.solve(b);
  }
  Eigen::Vector2d operator()(const Eigen::Vector2d& p) const {
    const Eigen::Index n = source_.rows();
    Eigen::Vector2d out = coefficients_.row(n).transpose() + coefficients_.row(n + 1).transpose() * p.x() +
                          coefficients_.row(n + 2).transpose() * p.y();
    for (Eigen::Index i = 0; i < n; ++i)
      out += coefficients_.row(i).transpose() * kernel((p - source_.row(i).transpose()).norm());
    return out;
  }

 private:
  static double kernel(double r) { return r > 0 ? r * r * std::log(r) : 0.0; }
  Eigen::MatrixX2d source_;
  Eigen::MatrixXd coefficients_;  ///< n kernel weights, then the affine part (constant, x, y)
};

/// The 68 points of the template warped so that the anchored ones land exactly on their anchors.
Points2 warp_template(const Points2& shape, const AnchorFile& anchors, double scale) {
  Eigen::MatrixX2d source(anchors.points.size(), 2), target(anchors.points.size(), 2);
  Eigen::Index i = 0;
  for (const auto& [k, p] : anchors.points) {
    source.row(i) = shape.row(k);
    target.row(i++) = scale * p.transpose();
  }
  ThinPlateSpline warp(source, target);
  Points2 out;
  for (int k = 0; k < 68; ++k) out.row(k) = warp(shape.row(k).transpose()).transpose();
  return out;
}

/// The front view with a pixel grid (faint every 10 px, labelled lines every 50 px) to read anchors off.
void write_grid_picture(const Image& image, const std::string& path) {
  cv::Mat bgr = to_bgr(image);
  cv::Mat minor = bgr.clone();
  for (int c = 10; c < std::max(bgr.cols, bgr.rows); c += 10) {
    cv::line(minor, {c, 0}, {c, bgr.rows - 1}, {255, 160, 0}, 1);
    cv::line(minor, {0, c}, {bgr.cols - 1, c}, {255, 160, 0}, 1);
  }
  cv::addWeighted(bgr, 0.8, minor, 0.2, 0, bgr);
  for (int c = 50; c < std::max(bgr.cols, bgr.rows); c += 50) {
    cv::line(bgr, {c, 0}, {c, bgr.rows - 1}, {200, 80, 0}, 1);
    cv::line(bgr, {0, c}, {bgr.cols - 1, c}, {200, 80, 0}, 1);
    cv::putText(bgr, std::to_string(c), {c + 2, 10}, cv::FONT_HERSHEY_PLAIN, 0.7, {0, 0, 160});
    cv::putText(bgr, std::to_string(c), {2, c - 2}, cv::FONT_HERSHEY_PLAIN, 0.7, {0, 0, 160});
  }
  if (!cv::imwrite(path, bgr)) throw std::runtime_error("cannot write picture '" + path + "'");
}

/// The front view with the landmarks: contours drawn as lines, points as dots (numbered if asked).
void write_landmark_picture(const Image& image, const Points2& points, bool labels, const std::string& path) {
  cv::Mat bgr = to_bgr(image);
  const double r = image.width / 160.0;
  auto pt = [&](int k) { return cv::Point(cvRound(points(k, 0)), cvRound(points(k, 1))); };
  // iBUG contours: jaw, brows, nose bridge, nostrils, eyes (closed), outer and inner lips (closed).
  const int runs[][3] = {{0, 16, 0},  {17, 21, 0}, {22, 26, 0}, {27, 30, 0}, {31, 35, 0},
                         {36, 41, 1}, {42, 47, 1}, {48, 59, 1}, {60, 67, 1}};
  for (const auto& run : runs) {
    for (int k = run[0]; k < run[1]; ++k) cv::line(bgr, pt(k), pt(k + 1), {60, 200, 60}, 1, cv::LINE_AA);
    if (run[2]) cv::line(bgr, pt(run[1]), pt(run[0]), {60, 200, 60}, 1, cv::LINE_AA);
  }
  for (int k = 0; k < 68; ++k) {
    cv::circle(bgr, pt(k), std::max(1, cvRound(r)), {30, 30, 230}, cv::FILLED, cv::LINE_AA);
    if (labels)
      cv::putText(bgr, std::to_string(k), pt(k) + cv::Point(3, -3), cv::FONT_HERSHEY_PLAIN, 0.6, {120, 0, 0});
  }
  if (!cv::imwrite(path, bgr)) throw std::runtime_error("cannot write picture '" + path + "'");
}

void run_annotate(const AnnotateArgs& args) {
  if (args.output.empty() && args.grid_picture.empty())
    throw std::runtime_error("annotate needs -o FILE (or --grid-picture P to only write the grid view)");
  LoadedMesh loaded = load_mesh_argument(args.mesh);
  const Mesh& mesh = loaded.mesh;
  BoundingBox box = bounding_box(mesh.positions);
  PreviewView view = PreviewView::framing(box, args.size, args.size);
  const Image* texture = loaded.texture.empty() ? nullptr : &loaded.texture;
  Preview full = render_preview(mesh, view, texture);
  if (!args.grid_picture.empty()) {
    write_grid_picture(full.image, args.grid_picture);
    std::printf("annotate: front view with a pixel grid written to %s\n", args.grid_picture.c_str());
    if (args.output.empty()) return;
  }

  // The welded parts; the shell is the largest one (the head's skin, not an eye, brow or tooth).
  std::vector<int> to_welded;
  Mesh welded = weld(mesh, 1e-6, &to_welded);
  std::vector<int> comp = connected_components(welded);
  std::vector<char> shell_tri(mesh.triangle_count());
  for (int t = 0; t < mesh.triangle_count(); ++t) shell_tri[t] = comp[to_welded[mesh.triangles(t, 0)]] == 0;
  std::vector<int> shell_vertices;
  for (int v = 0; v < mesh.vertex_count(); ++v)
    if (comp[to_welded[v]] == 0) shell_vertices.push_back(v);
  Preview shell = render_preview(mesh, view, nullptr, {200, 200, 205}, {255, 255, 255}, shell_tri);

  Points2 points;
  std::string how;
  if (!args.anchors.empty()) {
    const AnchorFile anchors = read_anchors(args.anchors);
    const std::string template_file = args.template_file.empty()
                                          ? annotations_folder() + "/anchors/template-ibug68.txt"
                                          : args.template_file;
    points =
        warp_template(read_template(template_file), anchors, static_cast<double>(args.size) / anchors.size);
    how = std::to_string(anchors.points.size()) + " anchors from " +
          std::filesystem::path(args.anchors).filename().string() + ", the rest by a thin-plate warp of " +
          std::filesystem::path(template_file).filename().string();
  } else {
    cv::Mat picture = to_bgr(full.image);
    cv::Rect2f face;
    std::string box_source;
    if (args.box.size() == 4) {
      face = cv::Rect2f(args.box[0], args.box[1], args.box[2], args.box[3]);
      box_source = "given";
    } else {
      auto faces = make_dlib_hog_detector(1)->detect(picture);
      if (faces.empty())
        throw std::runtime_error("no face found on the front view of '" + args.mesh +
                                 "': give one with --box X Y W H (pixels of a --size picture), or "
                                 "key points with --anchors FILE");
      face = faces[0];
      box_source = "dlib HOG detector";
    }
    FitResult fit = make_dlib_fitter()->fit(picture, face);
    for (int k = 0; k < 68; ++k) points.row(k) << fit.landmarks(k, 0), fit.landmarks(k, 1);
    std::ostringstream s;
    s << "face box (" << box_source << "): " << face.x << " " << face.y << " " << face.width << " "
      << face.height << "; points by dlib's 68-point predictor";
    how = s.str();
  }

  // Cast each point back onto the shell: the nearest shell pixel, then the triangle corner with the
  // largest barycentric weight; a vertex already taken yields to the next corner / nearest free one.
  const double depth_tolerance = 0.08 * (box.max.z() - box.min.z()) * 0.5 * args.size / view.half_height;
  // Through an open eye socket (a head without eyeballs) the ray meets the inside of the back of the
  // head, which passes the depth test: only surface facing the viewer may take a landmark.
  const Eigen::Vector3d origin = view.project(Eigen::Vector3d::Zero());
  auto faces_viewer = [&](const Eigen::Vector3d& normal) { return view.project(normal).z() > origin.z(); };
  std::vector<char> front_triangle(mesh.triangle_count());
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    const Eigen::Vector3d a = mesh.positions.row(mesh.triangles(t, 0)),
                          b = mesh.positions.row(mesh.triangles(t, 1)),
                          c = mesh.positions.row(mesh.triangles(t, 2));
    front_triangle[t] = faces_viewer((b - a).cross(c - a));
  }
  const Points normals = vertex_normals(welded.positions, welded.triangles);
  std::vector<int> landmarks;
  std::vector<char> taken(welded.vertex_count(), 0);
  for (int k = 0; k < 68; ++k) {
    if (!std::isfinite(points(k, 0)) || !std::isfinite(points(k, 1)))
      throw std::runtime_error("landmark " + std::to_string(k) + " has no finite picture position");
    const int px = std::clamp(static_cast<int>(points(k, 0)), 0, args.size - 1);
    const int py = std::clamp(static_cast<int>(points(k, 1)), 0, args.size - 1);
    int best = -1;
    double best_d = 1e18;
    for (int r = 0; r < args.size && best < 0; r = r ? r * 2 : 1)
      for (int y = std::max(0, py - r); y <= std::min(args.size - 1, py + r); ++y)
        for (int x = std::max(0, px - r); x <= std::min(args.size - 1, px + r); ++x) {
          const size_t i = static_cast<size_t>(y) * args.size + x;
          // Only the shell where it is the front surface: through the eye and mouth openings the ray
          // would hit the inside of the head.
          if (shell.triangle[i] < 0 || shell.depth[i] < full.depth[i] - depth_tolerance ||
              !front_triangle[shell.triangle[i]])
            continue;
          double d = (x - px) * (x - px) + (y - py) * (y - py);
          if (d < best_d) best_d = d, best = static_cast<int>(i);
        }
    if (best < 0) throw std::runtime_error("landmark " + std::to_string(k) + " does not fall on the mesh");
    const int t = shell.triangle[best];
    // Among the mesh's front-facing shell vertices, the one projecting nearest to the point.
    Eigen::Vector3d target(points(k, 0), points(k, 1), 0);
    int chosen = -1;
    double chosen_d = 1e18;
    for (int c = 0; c < 3; ++c) {
      int v = mesh.triangles(t, c);
      Eigen::Vector3d p = view.project(mesh.positions.row(v));
      double d = (p.head<2>() - target.head<2>()).squaredNorm();
      if (!taken[to_welded[v]] && d < chosen_d) chosen = v, chosen_d = d;
    }
    if (chosen < 0) {  // all three corners taken: nearest free shell vertex in the picture
      for (int v : shell_vertices) {
        if (!faces_viewer(normals.row(to_welded[v]).transpose())) continue;
        Eigen::Vector3d p = view.project(mesh.positions.row(v));
        double d = (p.head<2>() - target.head<2>()).squaredNorm() - 1e-3 * p.z();
        if (!taken[to_welded[v]] && d < chosen_d) chosen = v, chosen_d = d;
      }
    }
    if (chosen < 0)
      throw std::runtime_error("landmark " + std::to_string(k) +
                               ": no free shell vertex faces the viewer (too small a mesh?)");
    taken[to_welded[chosen]] = 1;
    landmarks.push_back(chosen);
  }

  std::ostringstream comment;
  comment << "68 iBUG landmarks of " << std::filesystem::path(loaded.path).filename().string() << " ("
          << mesh.vertex_count() << " vertices), made by `toonface annotate`\n"
          << "front view " << args.size << " px, " << how << ", cast onto the shell\n"
          << "position-hash: " << position_hash(mesh.positions);
  write_landmarks(landmarks, args.output, comment.str());

  Points2 placed;  // where the chosen vertices are seen
  for (int k = 0; k < 68; ++k) placed.row(k) = view.project(mesh.positions.row(landmarks[k])).head<2>();
  if (!args.picture.empty()) write_landmark_picture(full.image, placed, args.labels, args.picture);
  if (!args.write_points.empty()) {
    std::ofstream out(args.write_points);
    out << "# 68 iBUG points of " << loaded.path << " seen in its " << args.size
        << " px front view (toonface annotate --write-points): x y per line\n";
    for (int k = 0; k < 68; ++k) out << placed(k, 0) << " " << placed(k, 1) << "\n";
    if (!out) throw std::runtime_error("cannot write '" + args.write_points + "'");
  }
  std::printf("annotate: 68 landmarks of %s written to %s\n", loaded.path.c_str(), args.output.c_str());
}

}  // namespace

void add_annotate_command(CLI::App& app) {
  auto args = std::make_shared<AnnotateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "annotate", "Place the 68 iBUG landmarks on a mesh (front render + dlib, or anchors + template warp)");
  cmd->add_option("mesh", args->mesh, "OBJ/PLY file or a jeeliz set folder")->required();
  cmd->add_option("-o,--output", args->output, "landmark file to write (one vertex index per line)");
  cmd->add_option("--picture", args->picture, "also write a PNG of the front view with the landmarks");
  cmd->add_flag("--labels", args->labels, "number the landmarks on the --picture");
  cmd->add_option("--box", args->box, "face box X Y W H in picture pixels when the detector finds none")
      ->expected(4);
  cmd->add_option("--size", args->size, "size of the front view in pixels")->check(CLI::Range(128, 4096));
  cmd->add_option("--anchors", args->anchors,
                  "key points instead of dlib: lines `K X Y` (iBUG index, pixels) and `size N`");
  cmd->add_option(
      "--template", args->template_file,
      "68-point shape warped onto the anchors (default avatar/annotations/anchors/template-ibug68.txt)");
  cmd->add_option("--grid-picture", args->grid_picture,
                  "write the front view with a pixel grid (to read anchors off); -o may then be left out");
  cmd->add_option("--write-points", args->write_points, "also write the landmarks' picture positions (x y)");
  cmd->callback([args] { run_annotate(*args); });
}

}  // namespace toonface::cli
