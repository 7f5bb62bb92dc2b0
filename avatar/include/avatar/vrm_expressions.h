#pragma once
/// \file vrm_expressions.h
/// \brief VRM expressions evaluated as the VRM 1.0 specification says: binary expressions, the
/// blink / lookAt / mouth overrides, then morph target and texture transform binds.

#include <avatar/gltf_scene.h>

#include <Eigen/Core>

#include <vector>

namespace toonface {

/// \brief What the expressions do to the avatar.
struct VrmExpressionEffect {
  std::vector<double> weights;             ///< per expression, after isBinary and the overrides
  std::vector<Eigen::VectorXd> morph;      ///< per mesh, per morph target, in [0, 1]
  std::vector<Eigen::Vector2d> uv_offset;  ///< per material: its base colour UV offset
  std::vector<Eigen::Vector2d> uv_scale;   ///< per material: its base colour UV scale
};

/// \brief Evaluates the scene's expressions at \p weights (one per GltfScene::expressions, clamped to
/// [0, 1]; missing ones are 0).
/// Ensures, in this order: a binary expression is 1 above 0.5, else 0; each expression's override
/// amount for the blink (blink, blinkLeft, blinkRight), lookAt (lookUp/Down/Left/Right) and mouth (aa ih
/// ou ee oh) groups is, for "block", 1 when its weight is > 0, for "blend" its weight; an expression of a
/// group is multiplied by 1 - the largest amount of the other expressions overriding that group, and a
/// binary one is then 0 unless that factor is 1; morph binds add weight * bind weight (clamped to [0, 1]);
/// texture transform binds add weight * (bind - the material's own) to its offset and scale.
VrmExpressionEffect evaluate_vrm_expressions(const GltfScene& scene, const std::vector<double>& weights);

}  // namespace toonface
