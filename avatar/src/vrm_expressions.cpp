#include <avatar/vrm_expressions.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace toonface {

namespace {

enum Group { kBlink, kLookAt, kMouth, kNone };

Group group_of(const VrmExpression& e) {
  if (!e.preset) return kNone;
  for (const char* n : {"blink", "blinkLeft", "blinkRight"})
    if (e.name == n) return kBlink;
  for (const char* n : {"lookUp", "lookDown", "lookLeft", "lookRight"})
    if (e.name == n) return kLookAt;
  for (const char* n : {"aa", "ih", "ou", "ee", "oh"})
    if (e.name == n) return kMouth;
  return kNone;
}

double amount(const std::string& type, double weight) {
  return type == "block" ? (weight > 0.0 ? 1.0 : 0.0) : type == "blend" ? weight : 0.0;
}

}  // namespace

VrmExpressionEffect evaluate_vrm_expressions(const GltfScene& scene, const std::vector<double>& weights) {
  const std::size_t n = scene.expressions.size();
  VrmExpressionEffect out;
  out.weights.assign(n, 0.0);
  for (std::size_t e = 0; e < n && e < weights.size(); ++e) {
    const double w = std::isnan(weights[e]) ? 0.0 : std::clamp(weights[e], 0.0, 1.0);
    out.weights[e] = scene.expressions[e].is_binary ? (w > 0.5 ? 1.0 : 0.0) : w;
  }
  // The overrides: per group, the largest amount among the expressions that override it.
  std::array<double, 3> override_amount{0, 0, 0};
  for (std::size_t e = 0; e < n; ++e) {
    const VrmExpression& x = scene.expressions[e];
    override_amount[kBlink] = std::max(override_amount[kBlink], amount(x.override_blink, out.weights[e]));
    override_amount[kLookAt] = std::max(override_amount[kLookAt], amount(x.override_look_at, out.weights[e]));
    override_amount[kMouth] = std::max(override_amount[kMouth], amount(x.override_mouth, out.weights[e]));
  }
  for (std::size_t e = 0; e < n; ++e) {
    const Group g = group_of(scene.expressions[e]);
    if (g == kNone) continue;
    const double factor = 1.0 - override_amount[std::size_t(g)];
    out.weights[e] *= scene.expressions[e].is_binary && factor < 1.0 ? 0.0 : factor;
  }

  for (const GltfMesh& m : scene.meshes)
    out.morph.push_back(Eigen::VectorXd::Zero(Eigen::Index(m.target_names.size())));
  for (const GltfMaterial& m : scene.materials)
    out.uv_offset.push_back(m.uv_offset), out.uv_scale.push_back(m.uv_scale);
  for (std::size_t e = 0; e < n; ++e) {
    const double w = out.weights[e];
    if (w == 0.0) continue;
    for (const VrmExpression::Bind& b : scene.expressions[e].binds)
      out.morph[std::size_t(b.mesh)][b.target] += w * b.weight;
    for (const VrmExpression::TextureTransformBind& t : scene.expressions[e].texture_transforms) {
      const GltfMaterial& m = scene.materials[std::size_t(t.material)];
      out.uv_offset[std::size_t(t.material)] += w * (t.offset - m.uv_offset);
      out.uv_scale[std::size_t(t.material)] += w * (t.scale - m.uv_scale);
    }
  }
  for (Eigen::VectorXd& v : out.morph) v = v.cwiseMax(0.0).cwiseMin(1.0);
  return out;
}

}  // namespace toonface
