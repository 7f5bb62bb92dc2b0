#pragma once
/// \file gltf_pose.h
/// \brief A glTF / VRM avatar posed on the CPU: morph targets, then linear blend skinning with the
/// head and neck bones turned by the tracked head rotation.

#include <avatar/gltf_scene.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace toonface {

/// \brief The head rotation in the avatar's world frame (glTF: +Y up, the avatar facing +Z): yaw > 0
/// turns the face to the viewer's right (+X), pitch > 0 tilts it down, roll > 0 tilts its top to the
/// viewer's left; R = Ry(yaw) Rx(pitch) Rz(roll), as RenderPose.
Eigen::Matrix3d gltf_head_rotation(double yaw, double pitch, double roll);

/// \brief Poses one avatar frame after frame (a solver object: the scene's rest data is precomputed once).
///
/// Represents: the scene's primitives at rest and the node hierarchy. pose() applies each mesh's morph
/// weights to its primitives, turns the neck bone by neck_share of the head rotation and the head bone
/// by the rest (about each bone's own origin, so that their product is the whole rotation and the head
/// rides on the neck), then skins every vertex (sum of weight * joint world * inverse bind) or, for
/// unskinned primitives, applies its node's world matrix; normals follow.
/// Requires: the scene stays unchanged while the poser is used (it keeps a reference).
/// Ensures: positions() are world coordinates in the file's units; with zero weights and the identity
/// rotation they are the avatar's rest pose; a vertex with no skin weight follows its node.
class GltfPoser {
 public:
  /// \brief \p arms_down_deg > 0 lowers the arms of a T-pose (upper arm bones within 30 degrees of
  /// horizontal) to that many degrees below horizontal, about the avatar's forward axis, as VTuber apps
  /// show a T-posed avatar; arms already down are left as they are.
  /// \throw std::invalid_argument if neck_share is outside [0, 1] or arms_down_deg outside [0, 90].
  explicit GltfPoser(const GltfScene& scene, double neck_share = 0.5, double arms_down_deg = 0.0);

  /// \brief Poses the avatar. \p mesh_weights: per mesh, one weight per morph target (a shorter or
  /// missing vector means zeros). \p head_rotation: see gltf_head_rotation(); ignored without a head bone.
  void pose(const std::vector<Eigen::VectorXd>& mesh_weights, const Eigen::Matrix3d& head_rotation);

  /// \brief Per primitive (GltfScene::primitives order), the last pose's world positions.
  const std::vector<Points>& positions() const { return positions_; }
  /// \brief Per primitive, the last pose's unit world normals: the file's (plus morph deltas) turned with
  /// the vertex, or, where the file has none, the posed triangles' area-weighted normals.
  const std::vector<Points>& normals() const { return normals_; }
  /// \brief The nodes' world matrices of the last pose.
  const std::vector<Eigen::Matrix4d>& node_worlds() const { return worlds_; }

  /// \brief The rest pose's box around the head: the vertices whose largest skin weight is on the head
  /// bone or a bone below it, and unskinned primitives of nodes below the head. Empty without a head bone.
  Eigen::AlignedBox3d head_box() const;

 private:
  void update_worlds(const Eigen::Matrix3d& neck, const Eigen::Matrix3d& head);
  Eigen::Matrix3d arm_turn(int bone) const;

  const GltfScene& scene_;
  double neck_share_;
  double arms_down_deg_;
  Eigen::Matrix3d left_arm_ = Eigen::Matrix3d::Identity(), right_arm_ = Eigen::Matrix3d::Identity();
  bool neck_carries_head_ = false;  // the head bone is below the neck bone: the turn is shared
  std::vector<Eigen::Matrix4d> worlds_;
  std::vector<std::vector<Eigen::Matrix4d>> joints_;  // per skin: joint world * inverse bind, this pose
  std::vector<Points> positions_;
  std::vector<Points> normals_;
};

}  // namespace toonface
