#include <avatar/gltf_pose.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace toonface {

namespace {

// The rotation by t times q's angle about q's axis.
Eigen::Matrix3d fraction(const Eigen::Matrix3d& r, double t) {
  const Eigen::AngleAxisd a(r);
  return Eigen::AngleAxisd(t * a.angle(), a.axis()).toRotationMatrix();
}

// The world rotation r applied to a bone about its own origin, written into its local matrix: with
// rest world W = P L, the turned world R W = P L Q for Q = W^-1 R W (rotation parts; W may scale).
Eigen::Matrix4d turned_local(const Eigen::Matrix4d& local, const Eigen::Matrix4d& rest_world,
                             const Eigen::Matrix3d& r) {
  Eigen::Matrix4d q = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d w = rest_world.topLeftCorner<3, 3>();
  q.topLeftCorner<3, 3>() = w.inverse() * r * w;
  return local * q;
}

bool is_below(const GltfScene& scene, int node, int ancestor) {
  std::size_t steps = 0;  // bounded: a broken file's parents may form a loop
  for (int n = node; n >= 0 && steps <= scene.nodes.size(); n = scene.nodes[std::size_t(n)].parent, ++steps)
    if (n == ancestor) return true;
  return false;
}

}  // namespace

Eigen::Matrix3d gltf_head_rotation(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

GltfPoser::GltfPoser(const GltfScene& scene, double neck_share, double arms_down_deg)
    : scene_(scene), neck_share_(neck_share), arms_down_deg_(arms_down_deg) {
  if (!(neck_share >= 0.0 && neck_share <= 1.0))
    throw std::invalid_argument("neck share " + std::to_string(neck_share) + " is not in [0, 1]");
  if (!(arms_down_deg >= 0.0 && arms_down_deg <= 90.0))
    throw std::invalid_argument("arms down " + std::to_string(arms_down_deg) + " is not in [0, 90] degrees");
  left_arm_ = arm_turn(scene.bones.left_upper_arm);
  right_arm_ = arm_turn(scene.bones.right_upper_arm);
  worlds_.resize(scene.nodes.size());
  for (std::size_t i = 0; i < scene.nodes.size(); ++i) worlds_[i] = scene.nodes[i].world;
  positions_.resize(scene.primitives.size());
  normals_.resize(scene.primitives.size());
  for (const GltfSkin& skin : scene.skins) joints_.emplace_back(skin.joints.size());
  neck_carries_head_ =
      scene.bones.neck >= 0 && scene.bones.head >= 0 && is_below(scene, scene.bones.head, scene.bones.neck);
  pose({}, Eigen::Matrix3d::Identity());
}

Eigen::Matrix3d GltfPoser::arm_turn(int bone) const {
  // The arm's direction: from the upper arm bone to its first child (the forearm), at rest.
  if (bone < 0 || arms_down_deg_ <= 0.0) return Eigen::Matrix3d::Identity();
  const Eigen::Vector3d from = scene_.nodes[std::size_t(bone)].world.topRightCorner<3, 1>();
  for (std::size_t c = 0; c < scene_.nodes.size(); ++c) {
    if (scene_.nodes[c].parent != bone) continue;
    const Eigen::Vector3d d = scene_.nodes[c].world.topRightCorner<3, 1>() - from;
    const double side = std::abs(d.x()), elevation = std::atan2(d.y(), side);
    if (!(side > 0.0) || std::abs(elevation) > 30.0 * M_PI / 180.0) break;  // not a T-pose arm
    // About +Z (the avatar faces +Z): negative turns +X down, positive turns -X down.
    const double angle = (arms_down_deg_ * M_PI / 180.0 + elevation) * (d.x() > 0 ? -1.0 : 1.0);
    return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  return Eigen::Matrix3d::Identity();
}

void GltfPoser::update_worlds(const Eigen::Matrix3d& neck, const Eigen::Matrix3d& head) {
  for (int i : scene_.node_order) {
    const GltfNode& n = scene_.nodes[std::size_t(i)];
    Eigen::Matrix4d local = n.local;
    if (i == scene_.bones.left_upper_arm) local = turned_local(local, n.world, left_arm_);
    if (i == scene_.bones.right_upper_arm) local = turned_local(local, n.world, right_arm_);
    if (i == scene_.bones.neck) local = turned_local(local, n.world, neck);
    if (i == scene_.bones.head) local = turned_local(local, n.world, head);
    worlds_[std::size_t(i)] = n.parent >= 0 ? worlds_[std::size_t(n.parent)] * local : local;
  }
}

void GltfPoser::pose(const std::vector<Eigen::VectorXd>& mesh_weights, const Eigen::Matrix3d& head_rotation) {
  const double share = neck_carries_head_ ? neck_share_ : 0.0;
  update_worlds(fraction(head_rotation, share), fraction(head_rotation, 1.0 - share));
  for (std::size_t s = 0; s < scene_.skins.size(); ++s) {  // once per skin, whatever shares it
    const GltfSkin& skin = scene_.skins[s];
    for (std::size_t j = 0; j < skin.joints.size(); ++j)
      joints_[s][j] = worlds_[std::size_t(skin.joints[j])] * skin.inverse_bind[j];
  }
  for (std::size_t k = 0; k < scene_.primitives.size(); ++k) {
    const GltfPrimitive& p = scene_.primitives[k];
    Points& out = positions_[k];
    Points& normals = normals_[k];
    out = p.positions;  // the same size every frame: no allocation
    const bool has_normals = p.normals.rows() == p.positions.rows();
    if (has_normals) normals = p.normals;
    if (p.mesh >= 0 && std::size_t(p.mesh) < mesh_weights.size()) {
      const Eigen::VectorXd& w = mesh_weights[std::size_t(p.mesh)];
      for (std::size_t t = 0; t < p.targets.size() && Eigen::Index(t) < w.size(); ++t) {
        const double wt = w[Eigen::Index(t)];
        if (wt == 0.0) continue;
        out += wt * p.targets[t].positions;
        if (has_normals && p.targets[t].normals.rows() == normals.rows())
          normals += wt * p.targets[t].normals;
      }
    }
    const GltfNode& node = scene_.nodes[std::size_t(p.node)];
    const Eigen::Matrix4d& own = worlds_[std::size_t(p.node)];
    const Eigen::Matrix3d own_normal = own.topLeftCorner<3, 3>().inverse().transpose();
    const bool skinned = node.skin >= 0 && p.joints.rows() > 0;
    for (Eigen::Index v = 0; v < out.rows(); ++v) {
      // The vertex's blended joint matrix (weights should sum to 1; sums off 1 are renormalised); a vertex
      // without any follows its node.
      Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
      double total = 0.0;
      for (int c = 0; skinned && c < 4; ++c) {
        const double w = p.weights(v, c);
        if (w <= 0.0) continue;
        m += w * joints_[std::size_t(node.skin)][std::size_t(p.joints(v, c))];
        total += w;
      }
      const Eigen::Vector4d x(out(v, 0), out(v, 1), out(v, 2), 1.0);
      if (total > 0.0) {
        m /= total;
        out.row(v) = (m * x).head<3>().transpose();
        // Normals by the linear part, as three.js skins them (joints rarely scale unevenly).
        if (has_normals) normals.row(v) = (m.topLeftCorner<3, 3>() * normals.row(v).transpose()).normalized();
      } else {
        out.row(v) = (own * x).head<3>().transpose();
        if (has_normals) normals.row(v) = (own_normal * normals.row(v).transpose()).normalized();
      }
    }
    if (!has_normals) normals = vertex_normals(out, p.triangles);
  }
}

Eigen::AlignedBox3d GltfPoser::head_box() const {
  Eigen::AlignedBox3d box;
  const int head = scene_.bones.head;
  if (head < 0) return box;
  GltfPoser rest(scene_, neck_share_, arms_down_deg_);
  for (std::size_t k = 0; k < scene_.primitives.size(); ++k) {
    const GltfPrimitive& p = scene_.primitives[k];
    const GltfNode& node = scene_.nodes[std::size_t(p.node)];
    const bool skinned = node.skin >= 0 && p.joints.rows() > 0;
    if (!skinned && !is_below(scene_, p.node, head)) continue;
    for (Eigen::Index v = 0; v < p.positions.rows(); ++v) {
      if (skinned) {
        int best = 0;
        for (int c = 1; c < 4; ++c)
          if (p.weights(v, c) > p.weights(v, best)) best = c;
        const int joint = scene_.skins[std::size_t(node.skin)].joints[std::size_t(p.joints(v, best))];
        if (p.weights(v, best) <= 0.0 || !is_below(scene_, joint, head)) continue;
      }
      box.extend(rest.positions_[k].row(v).transpose());
    }
  }
  return box;
}

}  // namespace toonface
