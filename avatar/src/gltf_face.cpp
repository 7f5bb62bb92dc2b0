#include <avatar/gltf_face.h>
#include <avatar/gltf_images.h>
#include <avatar/gltf_pose.h>
#include <avatar/gltf_preview.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace toonface {

namespace {

bool is_below(const GltfScene& scene, int node, int ancestor) {
  std::size_t steps = 0;  // bounded: a broken file's parents may form a loop
  for (int n = node; n >= 0 && steps <= scene.nodes.size(); n = scene.nodes[std::size_t(n)].parent, ++steps)
    if (n == ancestor) return true;
  return false;
}

bool skinned(const GltfScene& scene, const GltfPrimitive& p) {
  return scene.nodes[std::size_t(p.node)].skin >= 0 && p.joints.rows() > 0;
}

/// The node of the joint carrying vertex v's largest skin weight, or -1 (no weight).
int main_joint(const GltfScene& scene, const GltfPrimitive& p, Eigen::Index v) {
  int best = 0;
  for (int c = 1; c < 4; ++c)
    if (p.weights(v, c) > p.weights(v, best)) best = c;
  if (!(p.weights(v, best) > 0.0)) return -1;
  const GltfSkin& skin = scene.skins[std::size_t(scene.nodes[std::size_t(p.node)].skin)];
  return skin.joints[std::size_t(p.joints(v, best))];
}

/// Per mesh, its primitives as the first node instancing it places them (scene.primitives indices).
std::map<int, std::vector<int>> instanced_meshes(const GltfScene& scene, std::map<int, int>* instances) {
  std::map<int, std::vector<int>> out;
  std::map<int, int> first_node;
  std::map<std::pair<int, int>, bool> seen;
  for (std::size_t k = 0; k < scene.primitives.size(); ++k) {
    const GltfPrimitive& p = scene.primitives[k];
    if (!first_node.count(p.mesh)) first_node[p.mesh] = p.node;
    if (!seen[{p.mesh, p.node}] && instances) ++(*instances)[p.mesh];
    seen[{p.mesh, p.node}] = true;
    if (first_node[p.mesh] == p.node) out[p.mesh].push_back(int(k));
  }
  return out;
}

std::string mesh_list(const GltfScene& scene, const std::map<int, std::vector<int>>& meshes) {
  std::string s;
  for (const auto& [m, prims] : meshes) s += (s.empty() ? "" : ", ") + gltf_mesh_label(scene, m);
  return s;
}

}  // namespace

std::string gltf_mesh_label(const GltfScene& scene, int mesh) {
  const std::string& name = scene.meshes[std::size_t(mesh)].name;
  return name.empty() ? "mesh " + std::to_string(mesh) : name;
}

GltfFace find_gltf_face(const GltfScene& scene, const std::string& mesh_name) {
  std::map<int, int> instances;
  const std::map<int, std::vector<int>> meshes = instanced_meshes(scene, &instances);
  const std::string& file = scene.path;
  if (meshes.empty()) throw std::runtime_error(file + ": no triangle mesh in the scene");
  auto vertices = [&](int m) {
    int n = 0;
    for (int k : meshes.at(m)) n += int(scene.primitives[std::size_t(k)].positions.rows());
    return n;
  };
  GltfFace face;
  if (!mesh_name.empty()) {
    std::vector<int> named;
    for (std::size_t m = 0; m < scene.meshes.size(); ++m)
      if (scene.meshes[m].name == mesh_name || "mesh " + std::to_string(m) == mesh_name)
        named.push_back(int(m));
    if (named.empty())
      throw std::runtime_error(file + ": no mesh named '" + mesh_name +
                               "' (meshes: " + mesh_list(scene, meshes) + ")");
    if (named.size() > 1)
      throw std::runtime_error(file + ": " + std::to_string(named.size()) + " meshes are named '" +
                               mesh_name + "': name one as mesh N (N = " + std::to_string(named[0]) + ", " +
                               std::to_string(named[1]) + ", ...)");
    if (!meshes.count(named[0]))
      throw std::runtime_error(file + ": mesh '" + mesh_name +
                               "' is not in the scene (meshes: " + mesh_list(scene, meshes) + ")");
    face.mesh = named[0];
    face.reason = "named by --target-mesh";
  } else if (meshes.size() == 1) {
    face.mesh = meshes.begin()->first;
    face.reason = "the only mesh";
  } else if (const int head = scene.bones.head; head >= 0) {
    int best = -1, best_count = 0;
    for (const auto& [m, prims] : meshes) {
      int count = 0;
      for (int k : prims) {
        const GltfPrimitive& p = scene.primitives[std::size_t(k)];
        if (!skinned(scene, p)) {
          if (is_below(scene, p.node, head)) count += int(p.positions.rows());
          continue;
        }
        for (Eigen::Index v = 0; v < p.positions.rows(); ++v) count += main_joint(scene, p, v) == head;
      }
      if (count > best_count) best = m, best_count = count;
    }
    if (best < 0)
      throw std::runtime_error(
          file + ": no face mesh found: no mesh follows the head bone '" +
          scene.nodes[std::size_t(head)].name +
          "'; name the face with --target-mesh NAME (meshes: " + mesh_list(scene, meshes) + ")");
    face.mesh = best;
    face.reason = "the most vertices on the head bone '" + scene.nodes[std::size_t(head)].name + "' (" +
                  std::to_string(best_count) + " of its " + std::to_string(vertices(best)) + ")";
  } else {
    int best = meshes.begin()->first;
    for (const auto& [m, prims] : meshes)
      if (vertices(m) > vertices(best)) best = m;
    face.mesh = best;
    face.reason = "no head bone: the mesh with the most vertices (" + std::to_string(vertices(best)) + ")";
  }
  if (instances[face.mesh] > 1)
    face.reason += "; instanced " + std::to_string(instances[face.mesh]) + " times, placed as the first";
  face.name = gltf_mesh_label(scene, face.mesh);
  face.primitives = meshes.at(face.mesh);
  face.node = scene.primitives[std::size_t(face.primitives[0])].node;

  const GltfPoser rest(scene, 0.5, 0.0);  // constructed at rest
  int n = 0;
  bool any_uvs = false;
  for (int k : face.primitives) {
    face.first_vertex.push_back(n);
    n += int(scene.primitives[std::size_t(k)].positions.rows());
    any_uvs = any_uvs || scene.primitives[std::size_t(k)].uvs.rows() > 0;
  }
  face.first_vertex.push_back(n);
  face.rest.positions.resize(n, 3);
  if (any_uvs) face.rest.uvs = TexCoords::Zero(n, 2);
  face.to_world.resize(std::size_t(n));
  std::vector<Triangles> tris;
  Eigen::Index triangles = 0;
  for (std::size_t i = 0; i < face.primitives.size(); ++i) {
    const GltfPrimitive& p = scene.primitives[std::size_t(face.primitives[i])];
    const int at = face.first_vertex[i];
    const Eigen::Index count = p.positions.rows();
    face.rest.positions.middleRows(at, count) = rest.positions()[std::size_t(face.primitives[i])];
    if (p.uvs.rows() == count) {
      face.rest.uvs.middleRows(at, count) = p.uvs;
      face.rest.uvs.middleRows(at, count).col(1) = (1.0 - p.uvs.col(1).array()).matrix();  // glTF: top-left
    }
    const GltfNode& node = scene.nodes[std::size_t(p.node)];
    for (Eigen::Index v = 0; v < count; ++v) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      double total = 0.0;
      for (int c = 0; skinned(scene, p) && c < 4; ++c) {
        const double w = p.weights(v, c);
        if (w <= 0.0) continue;
        const GltfSkin& skin = scene.skins[std::size_t(node.skin)];
        const std::size_t j = std::size_t(p.joints(v, c));
        m +=
            w * (scene.nodes[std::size_t(skin.joints[j])].world * skin.inverse_bind[j]).topLeftCorner<3, 3>();
        total += w;
      }
      m = total > 0.0 ? Eigen::Matrix3d(m / total) : Eigen::Matrix3d(node.world.topLeftCorner<3, 3>());
      const double det = m.determinant();
      if (!std::isfinite(det) || std::abs(det) < 1e-12 * std::pow(m.norm(), 3) || m.norm() == 0.0)
        throw std::runtime_error(file + ": mesh '" + face.name + "' vertex " + std::to_string(at + v) +
                                 ": its rest skin matrix is singular");
      face.to_world[std::size_t(at + v)] = m;
    }
    tris.push_back((p.triangles.array() + at).matrix());
    triangles += p.triangles.rows();
  }
  face.rest.triangles.resize(triangles, 3);
  Eigen::Index t = 0;
  for (const Triangles& part : tris) {
    face.rest.triangles.middleRows(t, part.rows()) = part;
    t += part.rows();
  }
  return face;
}

std::vector<Points> gltf_face_local_deltas(const GltfFace& face, const Points& world) {
  if (world.rows() != face.rest.vertex_count() || world.cols() != 3)
    throw std::invalid_argument("face displacements: " + std::to_string(world.rows()) + " rows for " +
                                std::to_string(face.rest.vertex_count()) + " vertices");
  std::vector<Points> out;
  for (std::size_t i = 0; i + 1 < face.first_vertex.size(); ++i) {
    const int at = face.first_vertex[i], count = face.first_vertex[i + 1] - at;
    Points local(count, 3);
    for (int v = 0; v < count; ++v) {
      local.row(v) = face.to_world[std::size_t(at + v)].partialPivLu().solve(world.row(at + v).transpose());
      // A badly conditioned skin (huge or nearly flat joint matrices) would write NaN or infinite targets
      // (the file stores them as 32-bit floats).
      if (!local.row(v).allFinite() || local.row(v).cwiseAbs().maxCoeff() > 1e30)
        throw std::runtime_error(
            "mesh '" + face.name + "' vertex " + std::to_string(at + v) +
            ": its rest skin matrix cannot be inverted (the morph target would not be finite)");
    }
    out.push_back(std::move(local));
  }
  return out;
}

BlendshapeRig gltf_face_rig(const GltfScene& scene, const GltfFace& face,
                            std::vector<std::string>* warnings) {
  BlendshapeRig rig;
  rig.name = face.name;
  rig.neutral = face.rest;
  const std::vector<std::string>& names = scene.meshes[std::size_t(face.mesh)].target_names;
  for (std::size_t t = 0; t < names.size(); ++t) {
    Points d(face.rest.vertex_count(), 3);
    for (std::size_t i = 0; i < face.primitives.size(); ++i) {
      const GltfPrimitive& p = scene.primitives[std::size_t(face.primitives[i])];
      for (Eigen::Index v = 0; v < p.positions.rows(); ++v) {
        const std::size_t at = std::size_t(face.first_vertex[i] + v);
        d.row(Eigen::Index(at)) = (face.to_world[at] * p.targets[t].positions.row(v).transpose()).transpose();
      }
    }
    rig.expressions.names.push_back(names[t]);
    rig.expressions.deltas.push_back(std::move(d));
  }
  for (int k : face.primitives) {
    const GltfPrimitive& p = scene.primitives[std::size_t(k)];
    if (p.material < 0 || p.uvs.rows() == 0) continue;
    const int image = scene.materials[std::size_t(p.material)].base_color_image;
    if (image < 0) continue;
    try {
      rig.texture = decode_gltf_image(scene.images[std::size_t(image)]);
    } catch (const std::exception& e) {
      if (warnings) warnings->push_back(e.what());
    }
    break;
  }
  return rig;
}

GltfFaceView gltf_face_view(const GltfScene& scene, const GltfFace& face, int size,
                            std::vector<std::string>* warnings) {
  if (size < 64 || size > 4096)
    throw std::invalid_argument("front view size " + std::to_string(size) + " is not in [64, 4096]");
  // Framed on the face's vertices that ride on the head (a whole-body mesh would leave the face tiny).
  BoundingBox box = bounding_box(face.rest.positions);
  if (const int head = scene.bones.head; head >= 0) {
    std::vector<int> on_head;
    for (std::size_t i = 0; i < face.primitives.size(); ++i) {
      const GltfPrimitive& p = scene.primitives[std::size_t(face.primitives[i])];
      for (Eigen::Index v = 0; v < p.positions.rows(); ++v) {
        const int joint = skinned(scene, p) ? main_joint(scene, p, v) : p.node;
        if (joint >= 0 && is_below(scene, joint, head)) on_head.push_back(face.first_vertex[i] + int(v));
      }
    }
    if (on_head.size() >= 3) {
      Points head_points(Eigen::Index(on_head.size()), 3);
      for (std::size_t k = 0; k < on_head.size(); ++k)
        head_points.row(Eigen::Index(k)) = face.rest.positions.row(on_head[k]);
      box = bounding_box(head_points);
    }
  }
  GltfFaceView out;
  out.view = PreviewView::framing(box, size, size, scene.vrm == "0.x" ? 180.0 : 0.0);
  std::vector<Image> textures(scene.images.size());
  for (const GltfMaterial& m : scene.materials) {
    if (m.base_color_image < 0 || !textures[std::size_t(m.base_color_image)].empty()) continue;
    try {
      textures[std::size_t(m.base_color_image)] =
          decode_gltf_image(scene.images[std::size_t(m.base_color_image)]);
    } catch (const std::exception& e) {
      if (warnings) warnings->push_back(std::string(e.what()) + ": drawn without");
    }
  }
  const GltfPoser rest(scene, 0.5, 0.0);
  out.picture = preview_gltf(scene, rest.positions(), textures, out.view);
  // The nearest surface of the whole avatar. A face vertex behind it (an eyelid tucked behind an eyeball, an
  // eye socket, skin under glasses) is hidden: only triangles with no hidden corner may take a landmark,
  // so a point at the edge of the eye lands on the lid's margin, not on the socket behind the eyeball.
  std::vector<float> nearest(std::size_t(size) * std::size_t(size), -std::numeric_limits<float>::infinity());
  for (std::size_t k = 0; k < scene.primitives.size(); ++k) {
    Mesh part;
    part.positions = rest.positions()[k];
    part.triangles = scene.primitives[k].triangles;
    const Preview shot = render_preview(part, out.view);
    for (std::size_t i = 0; i < nearest.size(); ++i) nearest[i] = std::max(nearest[i], shot.depth[i]);
  }
  const double tolerance = 0.01 * (box.max - box.min).norm();
  std::vector<char> hidden(std::size_t(face.rest.vertex_count()), 0);
  for (int v = 0; v < face.rest.vertex_count(); ++v) {
    const Eigen::Vector3d p = out.view.project(face.rest.positions.row(v).transpose());
    const int x = int(std::floor(p.x())), y = int(std::floor(p.y()));
    if (x < 0 || y < 0 || x >= size || y >= size) continue;
    hidden[std::size_t(v)] = p.z() < nearest[std::size_t(y) * std::size_t(size) + std::size_t(x)] - tolerance;
  }
  out.seen = face.rest;
  Eigen::Index kept = 0;
  for (Eigen::Index t = 0; t < face.rest.triangles.rows(); ++t) {
    const auto tri = face.rest.triangles.row(t);
    if (!hidden[std::size_t(tri(0))] && !hidden[std::size_t(tri(1))] && !hidden[std::size_t(tri(2))])
      out.seen.triangles.row(kept++) = tri;
  }
  out.seen.triangles.conservativeResize(kept, 3);
  out.face = render_preview(out.seen, out.view);
  return out;
}

}  // namespace toonface
