// toonface annotate: places the 68 iBUG landmarks on a mesh, reproducibly. The mesh is rendered
// from the front, dlib's detector and 68-point predictor run on the picture, and each point is cast
// back onto the mesh's shell (the welded part that is not an eye, brow or tooth).
#include <avatar/mesh_io.h>
#include <avatar/preview.h>

#include <tracking/dlib_tracker.h>
#include <tracking/face_detector.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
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
};

cv::Mat to_bgr(const Image& im) {
  cv::Mat rgba(im.height, im.width, CV_8UC4, const_cast<std::uint8_t*>(im.rgba.data()));
  cv::Mat bgr;
  cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
  return bgr;
}

void run_annotate(const AnnotateArgs& args) {
  LoadedMesh loaded = load_mesh_argument(args.mesh);
  const Mesh& mesh = loaded.mesh;
  std::vector<int> to_welded;
  Mesh welded = weld(mesh, 1e-6, &to_welded);
  std::vector<int> comp = connected_components(welded);
  std::vector<char> shell_tri(mesh.triangle_count());
  for (int t = 0; t < mesh.triangle_count(); ++t) shell_tri[t] = comp[to_welded[mesh.triangles(t, 0)]] == 0;

  // Frame the whole mesh from the front.
  std::vector<int> shell_vertices;
  for (int v = 0; v < mesh.vertex_count(); ++v)
    if (comp[to_welded[v]] == 0) shell_vertices.push_back(v);
  BoundingBox box = bounding_box(mesh.positions);
  PreviewView view = PreviewView::framing(box, args.size, args.size);
  const Image* texture = loaded.texture.empty() ? nullptr : &loaded.texture;
  Preview full = render_preview(mesh, view, texture);
  Preview shell = render_preview(mesh, view, nullptr, {200, 200, 205}, {255, 255, 255}, shell_tri);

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
                               "': give one with --box X Y W H (pixels of a --size picture)");
    face = faces[0];
    box_source = "dlib HOG detector";
  }
  FitResult fit = make_dlib_fitter()->fit(picture, face);

  // Cast each point back onto the shell: the nearest shell pixel, then the triangle corner with the
  // largest barycentric weight; a vertex already taken yields to the next corner / nearest free one.
  const double depth_tolerance = 0.08 * (box.max.z() - box.min.z()) * 0.5 * args.size / view.half_height;
  std::vector<int> landmarks;
  std::vector<char> taken(welded.vertex_count(), 0);
  for (int k = 0; k < 68; ++k) {
    const int px = std::clamp(static_cast<int>(fit.landmarks(k, 0)), 0, args.size - 1);
    const int py = std::clamp(static_cast<int>(fit.landmarks(k, 1)), 0, args.size - 1);
    int best = -1;
    double best_d = 1e18;
    for (int r = 0; r < args.size && best < 0; r = r ? r * 2 : 1)
      for (int y = std::max(0, py - r); y <= std::min(args.size - 1, py + r); ++y)
        for (int x = std::max(0, px - r); x <= std::min(args.size - 1, px + r); ++x) {
          const size_t i = static_cast<size_t>(y) * args.size + x;
          // Only the shell where it is the front surface: through the eye and mouth openings the ray
          // would hit the inside of the head.
          if (shell.triangle[i] < 0 || shell.depth[i] < full.depth[i] - depth_tolerance) continue;
          double d = (x - px) * (x - px) + (y - py) * (y - py);
          if (d < best_d) best_d = d, best = static_cast<int>(i);
        }
    if (best < 0) throw std::runtime_error("landmark " + std::to_string(k) + " does not fall on the mesh");
    const int t = shell.triangle[best];
    // Among the mesh's front-facing shell vertices, the one projecting nearest to the point.
    Eigen::Vector3d target(fit.landmarks(k, 0), fit.landmarks(k, 1), 0);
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
        Eigen::Vector3d p = view.project(mesh.positions.row(v));
        double d = (p.head<2>() - target.head<2>()).squaredNorm() - 1e-3 * p.z();
        if (!taken[to_welded[v]] && d < chosen_d) chosen = v, chosen_d = d;
      }
    }
    taken[to_welded[chosen]] = 1;
    landmarks.push_back(chosen);
  }

  std::ostringstream comment;
  comment << "68 iBUG landmarks of " << std::filesystem::path(loaded.path).filename().string() << " ("
          << mesh.vertex_count() << " vertices), made by `toonface annotate`\n"
          << "front view " << args.size << " px, face box (" << box_source << "): " << face.x << " " << face.y
          << " " << face.width << " " << face.height
          << "; points by dlib's 68-point predictor, cast onto the shell\n"
          << "position-hash: " << position_hash(mesh.positions);
  write_landmarks(landmarks, args.output, comment.str());

  if (!args.picture.empty()) {
    Image pic = full.image;
    for (int k = 0; k < 68; ++k) {
      Eigen::Vector3d p = view.project(mesh.positions.row(landmarks[k]));
      draw_dot(pic, p.x(), p.y(), args.size / 160.0, {230, 30, 30});
    }
    write_png(pic, args.picture);
  }
  std::printf("annotate: 68 landmarks of %s written to %s\n", loaded.path.c_str(), args.output.c_str());
}

}  // namespace

void add_annotate_command(CLI::App& app) {
  auto args = std::make_shared<AnnotateArgs>();
  CLI::App* cmd =
      app.add_subcommand("annotate", "Place the 68 iBUG landmarks on a mesh (front render + dlib)");
  cmd->add_option("mesh", args->mesh, "OBJ/PLY file or a jeeliz set folder")->required();
  cmd->add_option("-o,--output", args->output, "landmark file to write (one vertex index per line)")
      ->required();
  cmd->add_option("--picture", args->picture, "also write a PNG of the front view with the landmarks");
  cmd->add_option("--box", args->box, "face box X Y W H in picture pixels when the detector finds none")
      ->expected(4);
  cmd->add_option("--size", args->size, "size of the front view in pixels")->check(CLI::Range(128, 4096));
  cmd->callback([args] { run_annotate(*args); });
}

}  // namespace toonface::cli
