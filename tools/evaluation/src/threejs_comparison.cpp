// toonface's glTF renders against three.js's (evaluation/threejs_comparison.h): the same camera written
// as VIEW.json, the same morph targets and head yaw given to tools/check-glb, each PNG compared.
#include "evaluation/threejs_comparison.h"

#include <avatar/arkit.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_scene.h>
#include <opencv2/imgcodecs.hpp>

#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace toonface {
namespace {

namespace fs = std::filesystem;

/// \p text as one shell word.
std::string shell_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// A fresh temporary folder, removed when the object goes.
class TemporaryDir {
 public:
  TemporaryDir() {
    std::string pattern = (fs::temp_directory_path() / "toonface_threejs_XXXXXX").string();
    if (!mkdtemp(pattern.data()))
      throw std::runtime_error("three.js comparison: cannot make a temporary folder");
    path_ = pattern;
  }
  ~TemporaryDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  TemporaryDir(const TemporaryDir&) = delete;
  TemporaryDir& operator=(const TemporaryDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Runs \p command through sh with stderr joined to stdout; "" on success, else why in one line: check-glb's
/// own error line when it printed one, else its last line, and the exit status.
std::string run_check_glb(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return "cannot start '" + command + "'";
  std::string output;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  if (status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  std::string error, last;
  std::istringstream lines(output);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line.front() == '{') continue;
    last = line;
    if (line.rfind("check-glb: error:", 0) == 0) error = line;
  }
  if (!error.empty()) return error;
  const std::string code = WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : "killed";
  return "check-glb failed (" + code + ")" + (last.empty() ? "" : ": " + last);
}

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

}  // namespace

std::vector<ThreejsCase> threejs_cases() {
  return {{"neutral", "", 0},
          {"jawOpen", "jawOpen", 0},
          {"eyeBlinkLeft", "eyeBlinkLeft", 0},
          {"mouthSmileLeft", "mouthSmileLeft", 0},
          {"yaw20", "", 20}};
}

nlohmann::json threejs_view(const GltfCamera& c) {
  const auto vec = [](const Eigen::Vector3d& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
  return {{"width", c.width},
          {"height", c.height},
          {"fov_y_deg", c.fov_y_deg},
          {"eye", vec(c.eye)},
          {"target", vec(c.target)},
          {"up", vec(c.up)},
          {"near", c.near},
          {"far", c.far},
          {"background", {255, 255, 255}}};
}

std::string threejs_weights(const GltfScene& scene, const std::vector<Eigen::VectorXd>& mesh_weights) {
  // check-glb sets a name on every mesh that has it, so a name must have one weight wherever it is.
  std::map<std::string, double> named;
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const std::vector<std::string>& names = scene.meshes[m].target_names;
    for (size_t t = 0; t < names.size(); ++t) {
      const double w = m < mesh_weights.size() && Eigen::Index(t) < mesh_weights[m].size()
                           ? mesh_weights[m][Eigen::Index(t)]
                           : 0.0;
      if (w != 0 && names[t].rfind("target ", 0) == 0)
        throw std::invalid_argument("mesh '" + scene.meshes[m].name + "' " + names[t] +
                                    " is unnamed: check-glb cannot set it");
      if (names[t].find_first_of(",=") != std::string::npos && w != 0)
        throw std::invalid_argument("morph target '" + names[t] +
                                    "' has ',' or '=': check-glb cannot set it");
      const auto [it, fresh] = named.emplace(names[t], w);
      if (!fresh && it->second != w)
        throw std::invalid_argument("morph target '" + names[t] + "' has weights " +
                                    format_number(it->second) + " and " + format_number(w) +
                                    " on two meshes: check-glb sets one for all");
    }
  }
  std::string out;
  for (const auto& [name, w] : named)
    if (w != 0) out += (out.empty() ? "" : ",") + name + "=" + format_number(w);
  return out;
}

ThreejsComparison compare_with_threejs(const std::string& avatar_path,
                                       const ThreejsComparisonOptions& options) {
  if (options.check_glb.empty()) throw std::invalid_argument("three.js comparison: no check-glb path given");
  if (!fs::exists(options.check_glb))
    throw std::runtime_error("three.js comparison: check-glb '" + options.check_glb + "' does not exist");
  if (!(options.timeout_s > 0)) throw std::invalid_argument("three.js comparison: the timeout must be > 0");
  const GltfScene scene = load_gltf_scene(avatar_path);
  const GltfDriveMap map = map_tracker_outputs(scene);

  GltfRenderOptions g;
  g.render.width = options.width;
  g.render.height = options.height;
  g.render.background = {255, 255, 255};
  g.render.backend = options.backend;
  g.framing = Framing::head;
  g.unlit = true;
  g.neck_share = 0;     // check-glb turns the head bone only
  g.arms_down_deg = 0;  // and keeps the file's pose
  std::unique_ptr<GlContext> context;
  if (options.backend == RenderBackend::gl)
    context = std::make_unique<HeadlessGlContext>();
  else
    context = std::make_unique<NoGlContext>();
  GltfRenderer renderer(*context, scene, g);

  ThreejsComparison out;
  out.avatar = avatar_path;
  out.width = options.width;
  out.height = options.height;
  out.camera = renderer.camera();

  std::unique_ptr<TemporaryDir> temporary;
  std::string dir = options.work_dir;
  if (dir.empty()) {
    temporary = std::make_unique<TemporaryDir>();
    dir = temporary->path();
  } else {
    fs::create_directories(dir);
  }
  const std::string view_path = dir + "/view.json";
  {
    std::ofstream view(view_path);
    view << threejs_view(out.camera).dump() << "\n";
    if (!view) throw std::runtime_error("three.js comparison: cannot write '" + view_path + "'");
  }
  ImageComparisonOptions compare;
  compare.tolerance = options.tolerance;

  for (const ThreejsCase& c : threejs_cases()) {
    const std::string where = "three.js comparison, case " + c.name + ": ";
    ArkitWeights arkit{};
    if (!c.arkit_shape.empty()) arkit[size_t(arkit_index(c.arkit_shape))] = 1.0;
    const std::vector<Eigen::VectorXd> weights = morph_weights(scene, map, arkit);
    std::string names;
    try {
      names = threejs_weights(scene, weights);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + e.what());
    }
    RenderPose pose;
    pose.yaw = c.head_yaw_deg * M_PI / 180.0;

    ThreejsCaseResult r;
    r.which = c;
    r.toonface = renderer.render(weights, pose, nullptr);
    const std::string png = dir + "/threejs_" + c.name + ".png";
    std::error_code ignored;
    fs::remove(png, ignored);
    std::string command = shell_quote(options.check_glb) + " " + shell_quote(avatar_path) + " --render " +
                          shell_quote(png) + " --view " + shell_quote(view_path) + " --unlit --timeout " +
                          format_number(options.timeout_s);
    if (!names.empty()) command += " --weights " + shell_quote(names);
    if (c.head_yaw_deg != 0) command += " --head-yaw " + format_number(c.head_yaw_deg);
    if (const std::string error = run_check_glb(command); !error.empty())
      throw std::runtime_error(where + error);
    r.threejs = cv::imread(png, cv::IMREAD_COLOR);
    if (r.threejs.empty()) throw std::runtime_error(where + "check-glb wrote no readable PNG '" + png + "'");
    if (r.threejs.size() != r.toonface.size())
      throw std::runtime_error(where + "three.js's render is " + std::to_string(r.threejs.cols) + "x" +
                               std::to_string(r.threejs.rows) + ", toonface's " +
                               std::to_string(r.toonface.cols) + "x" + std::to_string(r.toonface.rows));
    r.comparison = compare_images(r.toonface, r.threejs, compare);
    r.threejs_weights = names;
    out.cases.push_back(std::move(r));
  }
  out.min_iou = 1;
  for (const ThreejsCaseResult& r : out.cases) out.min_iou = std::min(out.min_iou, r.comparison.iou);
  return out;
}

}  // namespace toonface
