// toonface assets: which assets the commands use and where they come from (built-in or the data
// folder), and pictures of the built-in heads drawn by a tiny software rasterizer (z-buffer,
// Gouraud shading, texture lookup) so they can be looked at without a GL context.
#include "commands.h"
#include "common.h"

#include <avatar/builtin.h>
#include <avatar/rig.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace toonface::cli {
namespace {

// ---------------------------------------------------------------- software rasterizer

/// An orthographic view: screen right, screen up, and the direction toward the camera.
struct View {
  Eigen::Vector3d right, up, toward;
};

View view_at(double yaw_degrees) {
  double a = yaw_degrees * M_PI / 180.0;
  // yaw 0 looks at the face (+z toward the camera); yaw 90 shows the subject's right side, facing right.
  Eigen::Vector3d toward(-std::sin(a), 0, std::cos(a));
  Eigen::Vector3d up(0, 1, 0);
  return {up.cross(toward), up, toward};
}

/// Per-vertex colours for meshes without a texture: skin, and eyeballs (components other than the
/// largest) white with an iris and pupil looking along +z.
std::vector<Eigen::Vector3d> vertex_colors(const Mesh& mesh) {
  const int n = mesh.vertex_count();
  std::vector<Eigen::Vector3d> color(n, Eigen::Vector3d(0.86, 0.66, 0.55));
  int count = 0;
  std::vector<int> comp = connected_components(mesh, &count);
  for (int c = 1; c < count; ++c) {
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    int members = 0;
    for (int v = 0; v < n; ++v)
      if (comp[v] == c) center += mesh.positions.row(v).transpose(), ++members;
    center /= std::max(members, 1);
    for (int v = 0; v < n; ++v) {
      if (comp[v] != c) continue;
      Eigen::Vector3d d = (mesh.positions.row(v).transpose() - center).normalized();
      double angle = std::acos(std::clamp(d.z(), -1.0, 1.0)) * 180.0 / M_PI;
      color[v] = angle < 14   ? Eigen::Vector3d(0.05, 0.05, 0.05)
                 : angle < 34 ? Eigen::Vector3d(0.25, 0.42, 0.55)
                              : Eigen::Vector3d(0.93, 0.92, 0.9);
    }
  }
  return color;
}

struct RenderOptions {
  int size = 256;
  double scale = 0.0;            // pixels per unit; 0 = fit
  Eigen::Vector2d center{0, 0};  // world point (in view coordinates) at the image centre
  bool landmarks = false;
};

cv::Mat render(const Mesh& mesh, const Points& positions, const Image& texture, const View& view,
               const RenderOptions& options) {
  const int W = options.size, H = options.size;
  cv::Mat image(H, W, CV_8UC3, cv::Scalar(235, 235, 235));
  std::vector<double> depth(static_cast<size_t>(W * H), -std::numeric_limits<double>::infinity());
  const int n = static_cast<int>(positions.rows());
  Points normals = vertex_normals(positions, mesh.triangles);
  std::vector<Eigen::Vector3d> colors = vertex_colors(mesh);
  std::vector<Eigen::Vector3d> screen(n);
  for (int v = 0; v < n; ++v) {
    Eigen::Vector3d p = positions.row(v).transpose();
    screen[v] = {W / 2.0 + options.scale * (p.dot(view.right) - options.center.x()),
                 H / 2.0 - options.scale * (p.dot(view.up) - options.center.y()), p.dot(view.toward)};
  }
  const Eigen::Vector3d light = (0.45 * view.right + 0.55 * view.up + view.toward).normalized();
  const bool textured = !texture.empty() && mesh.has_uvs();
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    const int i0 = mesh.triangles(t, 0), i1 = mesh.triangles(t, 1), i2 = mesh.triangles(t, 2);
    const Eigen::Vector3d &a = screen[i0], &b = screen[i1], &c = screen[i2];
    double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (std::abs(area) < 1e-12) continue;
    const bool back = area > 0;  // screen y points down: counter-clockwise in the world is negative here
    int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x(), b.x(), c.x()}))));
    int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({a.x(), b.x(), c.x()}))));
    int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y(), b.y(), c.y()}))));
    int y1 = std::min(H - 1, static_cast<int>(std::ceil(std::max({a.y(), b.y(), c.y()}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        double px = x + 0.5, py = y + 0.5;
        double w0 = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) / area;
        double w1 = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) / area;
        double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        double z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        double& zb = depth[static_cast<size_t>(y * W + x)];
        if (z <= zb) continue;
        zb = z;
        Eigen::Vector3d rgb;
        if (back) {
          rgb = Eigen::Vector3d(0.22, 0.06, 0.07);  // the inside (mouth cavity) seen through an opening
        } else {
          Eigen::Vector3d nrm =
              (w0 * normals.row(i0) + w1 * normals.row(i1) + w2 * normals.row(i2)).transpose();
          double lambert = std::max(0.0, nrm.normalized().dot(light));
          Eigen::Vector3d base;
          if (textured) {
            double u = w0 * mesh.uvs(i0, 0) + w1 * mesh.uvs(i1, 0) + w2 * mesh.uvs(i2, 0);
            double v = w0 * mesh.uvs(i0, 1) + w1 * mesh.uvs(i1, 1) + w2 * mesh.uvs(i2, 1);
            int tx = std::clamp(static_cast<int>(u * texture.width), 0, texture.width - 1);
            int ty = std::clamp(static_cast<int>((1.0 - v) * texture.height), 0, texture.height - 1);
            const std::uint8_t* px8 = &texture.rgba[static_cast<size_t>(4 * (ty * texture.width + tx))];
            base = Eigen::Vector3d(px8[0], px8[1], px8[2]) / 255.0;
          } else {
            base = w0 * colors[i0] + w1 * colors[i1] + w2 * colors[i2];
          }
          rgb = base * (0.3 + 0.75 * lambert);
        }
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(std::clamp(rgb.z() * 255.0, 0.0, 255.0)),
                                              static_cast<uchar>(std::clamp(rgb.y() * 255.0, 0.0, 255.0)),
                                              static_cast<uchar>(std::clamp(rgb.x() * 255.0, 0.0, 255.0)));
      }
  }
  if (options.landmarks)
    for (size_t k = 0; k < mesh.features.size(); ++k) {
      const Eigen::Vector3d& s = screen[mesh.features[k]];
      int x = static_cast<int>(s.x()), y = static_cast<int>(s.y());
      if (x < 0 || y < 0 || x >= W || y >= H) continue;
      bool visible = s.z() >= depth[static_cast<size_t>(y * W + x)] - 0.3;
      cv::circle(image, {x, y}, 2, visible ? cv::Scalar(40, 200, 40) : cv::Scalar(40, 40, 200), -1);
    }
  return image;
}

/// Fits the neutral's box in the image (same framing for all poses of one rig).
RenderOptions framing(const Points& positions, const View& view, int size, bool landmarks) {
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (int v = 0; v < positions.rows(); ++v) {
    Eigen::Vector3d p = positions.row(v).transpose();
    Eigen::Vector2d s(p.dot(view.right), p.dot(view.up));
    lo = lo.cwiseMin(s);
    hi = hi.cwiseMax(s);
  }
  RenderOptions o;
  o.size = size;
  o.scale = 0.9 * size / std::max(hi.x() - lo.x(), hi.y() - lo.y());
  o.center = 0.5 * (lo + hi);
  o.landmarks = landmarks;
  return o;
}

void put_label(cv::Mat& image, const std::string& text) {
  cv::putText(image, text, {4, image.rows - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(30, 30, 30), 1,
              cv::LINE_AA);
}

Eigen::VectorXd weights_for(const BlendshapeRig& rig,
                            const std::vector<std::pair<std::string, double>>& named) {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.expressions.size());
  for (const auto& [name, value] : named) {
    int k = rig.expressions.find(name);
    if (k < 0) throw std::runtime_error("rig '" + rig.name + "' has no expression '" + name + "'");
    w[k] = value;
  }
  return w;
}

void write_png(const cv::Mat& image, const std::string& path) {
  if (!cv::imwrite(path, image)) throw std::runtime_error("cannot write '" + path + "'");
  std::printf("wrote %s\n", path.c_str());
}

/// Front and side pictures of the built-in heads: neutral, random identities, expressions, cartoon.
void render_builtin(const std::string& dir, int size) {
  fs::create_directories(dir);
  const BlendshapeRig human = builtin_human_rig();
  const View front = view_at(0), side = view_at(90), three_quarter = view_at(35);
  const RenderOptions of = framing(human.neutral.positions, front, size, false);
  const RenderOptions os = framing(human.neutral.positions, side, size, false);
  const Image none;
  {
    std::vector<cv::Mat> tiles;
    tiles.push_back(render(human.neutral, human.neutral.positions, none, front, of));
    tiles.push_back(render(human.neutral, human.neutral.positions, none, side, os));
    RenderOptions ol = of;
    ol.landmarks = true;
    tiles.push_back(render(human.neutral, human.neutral.positions, none, front, ol));
    tiles.push_back(render(human.neutral, human.neutral.positions, none, three_quarter, of));
    put_label(tiles[0], "mean head");
    put_label(tiles[2], "68 landmarks");
    cv::Mat row;
    cv::hconcat(tiles, row);
    write_png(row, dir + "/builtin_human_neutral.png");
  }
  {
    std::vector<cv::Mat> tiles;
    for (std::uint64_t seed : {1, 2, 3}) {
      Eigen::VectorXd a = builtin_identity_coefficients(seed, human.identities.size());
      Points p = human.evaluate(a, Eigen::VectorXd::Zero(human.expressions.size()));
      tiles.push_back(render(human.neutral, p, none, front, of));
      tiles.push_back(render(human.neutral, p, none, side, os));
      put_label(tiles[tiles.size() - 2], "identity seed " + std::to_string(seed));
    }
    cv::Mat row;
    cv::hconcat(tiles, row);
    write_png(row, dir + "/builtin_human_identities.png");
  }
  const std::vector<std::pair<std::string, std::vector<std::pair<std::string, double>>>> poses = {
      {"jawOpen", {{"jawOpen", 1.0}}},
      {"smile", {{"mouthSmile_L", 1.0}, {"mouthSmile_R", 1.0}}},
      {"blink L", {{"eyeBlink_L", 1.0}}},
      {"brows up, eyes wide",
       {{"browInnerUp_L", 1.0},
        {"browInnerUp_R", 1.0},
        {"browOuterUp_L", 1.0},
        {"browOuterUp_R", 1.0},
        {"eyeWide_L", 1.0},
        {"eyeWide_R", 1.0}}},
      {"pucker", {{"mouthPucker", 1.0}}},
      {"frown, brows down",
       {{"mouthFrown_L", 1.0}, {"mouthFrown_R", 1.0}, {"browDown_L", 1.0}, {"browDown_R", 1.0}}},
      {"funnel", {{"mouthFunnel", 1.0}}},
      {"cheek puff", {{"cheekPuff_L", 1.0}, {"cheekPuff_R", 1.0}}},
  };
  auto expression_sheet = [&](const BlendshapeRig& rig, const Image& tex, const std::string& path) {
    const RenderOptions f = framing(rig.neutral.positions, front, size, false);
    const RenderOptions s = framing(rig.neutral.positions, side, size, false);
    std::vector<cv::Mat> top, bottom;
    for (const auto& [label, named] : poses) {
      Points p = rig.evaluate(weights_for(rig, named));
      top.push_back(render(rig.neutral, p, tex, front, f));
      put_label(top.back(), label);
      bottom.push_back(render(rig.neutral, p, tex,
                              label == "jawOpen" || label == "pucker" ? side : three_quarter,
                              label == "jawOpen" || label == "pucker" ? s : f));
    }
    cv::Mat a, b, sheet;
    cv::hconcat(top, a);
    cv::hconcat(bottom, b);
    cv::vconcat(a, b, sheet);
    write_png(sheet, path);
  };
  expression_sheet(human, none, dir + "/builtin_human_expressions.png");
  const BlendshapeRig cartoon = builtin_cartoon_rig();
  {
    const RenderOptions f = framing(cartoon.neutral.positions, front, size, false);
    const RenderOptions s = framing(cartoon.neutral.positions, side, size, false);
    RenderOptions fl = f;
    fl.landmarks = true;
    std::vector<cv::Mat> tiles = {
        render(cartoon.neutral, cartoon.neutral.positions, cartoon.texture, front, f),
        render(cartoon.neutral, cartoon.neutral.positions, cartoon.texture, side, s),
        render(cartoon.neutral, cartoon.neutral.positions, cartoon.texture, three_quarter, f),
        render(cartoon.neutral, cartoon.neutral.positions, none, front, fl)};
    put_label(tiles[3], "68 landmarks");
    cv::Mat row;
    cv::hconcat(tiles, row);
    write_png(row, dir + "/builtin_cartoon_neutral.png");
  }
  expression_sheet(cartoon, cartoon.texture, dir + "/builtin_cartoon_expressions.png");
}

// ---------------------------------------------------------------- the asset list

struct AssetLine {
  std::string role, name, source, detail;
  bool in_use = false;
};

std::vector<AssetLine> list_assets(const std::optional<std::string>& data) {
  std::vector<AssetLine> lines;
  auto exists = [&](const std::string& rel) { return data && fs::exists(fs::path(*data) / rel); };
  // Human head model (build-pca --from-rig, eval-reconstruct, build-avatar): ICT when present.
  const bool ict =
      exists("meshes/ict-facekit/head_skin_shapes.bin") && exists("meshes/ict-facekit/head_skin.obj");
  lines.push_back({"human head model", "ict", ict ? *data + "/meshes/ict-facekit" : "(absent)",
                   "ICT-FaceKit light: 100 identity modes, ARKit expressions (MIT)", ict});
  lines.push_back({"human head model", "builtin-human",
                   "built-in (generated by avatar/src/builtin_human.cpp)", "", !ict});
  // Cartoon avatars: jeeliz sets when present, else the built-in cartoon.
  std::vector<std::string> sets;
  if (data && fs::is_directory(fs::path(*data) / "meshes/jeeliz"))
    for (const auto& entry : fs::directory_iterator(fs::path(*data) / "meshes/jeeliz"))
      if (fs::exists(entry.path() / "base.obj")) sets.push_back(entry.path().filename().string());
  std::sort(sets.begin(), sets.end());
  for (const std::string& s : sets)
    lines.push_back({"cartoon avatar", "jeeliz:" + s, *data + "/meshes/jeeliz/" + s,
                     "11 blendshapes (Apache-2.0)", s == "boy"});
  const bool boy = std::find(sets.begin(), sets.end(), "boy") != sets.end();
  lines.push_back({"cartoon avatar", "builtin-cartoon",
                   "built-in (generated by avatar/src/builtin_cartoon.cpp)", "", !boy});
  const bool mediapipe = exists("meshes/mediapipe/canonical_face_model.obj");
  lines.push_back({"face mesh", "mediapipe", mediapipe ? *data + "/meshes/mediapipe" : "(absent)",
                   "MediaPipe canonical face, 468 vertices (Apache-2.0)", mediapipe});
  const std::string dlib = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
  const bool has_dlib = fs::exists(dlib);
  lines.push_back({"landmark model", "dlib-68", has_dlib ? dlib : "(absent: apt install libdlib-data)",
                   "trained on iBUG 300-W: research, non-commercial use only", has_dlib});
  const std::string cascades = "/usr/share/opencv4/haarcascades";
  lines.push_back({"face detector", "opencv-haar",
                   fs::is_directory(cascades) ? cascades : "(absent: opencv-data)", "",
                   fs::is_directory(cascades)});
  for (const std::string clip : {"franck.webm", "cap12_edit.webm", "cap13_edit2.webm"}) {
    bool here = exists("video/" + clip);
    lines.push_back({"video", clip, here ? *data + "/video/" + clip : "(absent)", "", here});
  }
  const bool faces = exists("faces/300w");
  lines.push_back({"landmarked photos", "300-W", faces ? *data + "/faces/300w" : "(absent)",
                   "research, non-commercial use only", faces});
  return lines;
}

void run_list(const std::string& data_flag, bool as_json) {
  const std::optional<std::string> data = find_data_dir(data_flag);
  std::vector<AssetLine> lines = list_assets(data);
  if (as_json) {
    nlohmann::json j;
    j["data_dir"] = data ? nlohmann::json(*data) : nlohmann::json(nullptr);
    for (const AssetLine& l : lines)
      j["assets"].push_back({{"role", l.role},
                             {"name", l.name},
                             {"source", l.source},
                             {"in_use", l.in_use},
                             {"detail", l.detail}});
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("data folder: %s\n",
              data ? data->c_str() : "none (flag, $TOONFACE_DATA, ../shared/data all absent)");
  std::printf("%-3s %-18s %-18s %s\n", "", "role", "asset", "source");
  for (const AssetLine& l : lines)
    std::printf("%-3s %-18s %-18s %s%s%s\n", l.in_use ? "*" : "", l.role.c_str(), l.name.c_str(),
                l.source.c_str(), l.detail.empty() ? "" : "  -- ", l.detail.c_str());
  std::printf("(* = in use by default)\n");
}

}  // namespace

void add_assets_command(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("assets", "List the assets in use and their sources; render the built-in heads");
  struct Options {
    bool list = false, json = false;
    std::string data, render_dir, export_dir;
    int size = 200;
  };
  auto options = std::make_shared<Options>();
  cmd->add_flag("--list", options->list, "List the assets and where they come from (default)");
  cmd->add_flag("--json", options->json, "With --list: print JSON");
  cmd->add_option("--data", options->data, "Data folder (default: $TOONFACE_DATA, then ../shared/data)");
  cmd->add_option("--render", options->render_dir,
                  "Write front/side pictures of the built-in heads to this folder");
  cmd->add_option("--size", options->size, "Picture tile size in pixels (with --render)")
      ->check(CLI::Range(64, 2048));
  cmd->callback([options] {
    if (!options->render_dir.empty()) {
      render_builtin(options->render_dir, options->size);
      if (!options->list) return;
    }
    run_list(options->data, options->json);
  });
}

}  // namespace toonface::cli
