#pragma once
/// \file gltf_face.h
/// \brief The face mesh of a user's glTF / VRM avatar, as one Mesh to clone expressions onto: which mesh
/// it is, where its vertices are at rest, how a displacement there becomes a morph target of the mesh,
/// and the front view that landmarks are found on.

#include <avatar/gltf_scene.h>
#include <avatar/mesh.h>
#include <avatar/preview.h>
#include <avatar/rig.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace toonface {

/// \brief One glTF mesh of a scene, as its first instancing node places it at rest.
///
/// Represents: scene.meshes[mesh] instanced by scene.nodes[node]; its triangle primitives (indices in
/// GltfScene::primitives, the file's order) concatenated into \c rest, primitive k's vertices starting at
/// first_vertex[k] (first_vertex.back() is the vertex count); per rest vertex the linear part of its rest
/// skin matrix (weights renormalised as GltfPoser does) or of its node's world matrix.
/// Ensures: rest.positions are GltfPoser's rest positions (arms not lowered) in the file's units; a morph
/// target displacement d of the mesh moves rest vertex v by to_world[v] * d.
struct GltfFace {
  int mesh = -1;
  int node = -1;
  std::vector<int> primitives;
  std::vector<int> first_vertex;
  Mesh rest;                              ///< positions, triangles; UVs (origin bottom-left, as OBJ) or none
  std::vector<Eigen::Matrix3d> to_world;  ///< per rest vertex
  std::string name;                       ///< the mesh's name, or "mesh N" when it has none
  std::string reason;                     ///< why this mesh, one line (for the user)
};

/// \brief The face mesh of \p scene: the mesh named \p mesh_name ("mesh N" for index N) if given; else
/// the only mesh; else, with a head bone, the mesh with the most vertices whose largest skin weight is on
/// the head bone itself (unskinned: the most vertices of meshes on nodes below the head; hair rides on
/// bones of its own, eyes on the eye bones); else the mesh with the most vertices.
/// \throw std::runtime_error naming the file: no mesh of that name (listing the names), a name two meshes
/// share, a mesh the scene does not instance, a head bone that no mesh follows (give --target-mesh), a
/// vertex whose rest skin matrix is singular.
GltfFace find_gltf_face(const GltfScene& scene, const std::string& mesh_name = "");

/// \brief "NAME" or "mesh N" for a mesh without a name (as gltf_drive_map.h names meshes).
std::string gltf_mesh_label(const GltfScene& scene, int mesh);

/// \brief The displacement of each face primitive's own POSITION (its node or bind space) that moves
/// its rest vertices by \p world (rest.vertex_count() x 3): to_world[v]^-1 * world[v], one Points per
/// face primitive.
/// \throw std::invalid_argument if \p world has the wrong row count.
std::vector<Points> gltf_face_local_deltas(const GltfFace& face, const Points& world);

/// \brief The face as a rig: rest as the neutral, the mesh's own morph targets as world displacements
/// (named as the file names them), the base colour texture of its first textured primitive (an image that
/// does not decode is left out, with a line in \p warnings).
BlendshapeRig gltf_face_rig(const GltfScene& scene, const GltfFace& face,
                            std::vector<std::string>* warnings = nullptr);

/// \brief A front view of the avatar's face, for finding its landmarks.
struct GltfFaceView {
  PreviewView view;  ///< square; framed on the face's head vertices (all of it without a head bone)
  Image picture;     ///< the whole avatar at rest, textured (preview_gltf): what a detector looks at
  /// face.rest with only the triangles whose corners are all the avatar's nearest surface (within 1 % of
  /// the framed box): an eyelid tucked behind an eyeball or skin under glasses cannot take a landmark.
  Mesh seen;
  Preview face;  ///< render_preview() of seen: with it, cast_landmarks(seen, view, face, points)
};

/// \brief Renders the face at rest from the front: along -Z onto an avatar facing +Z (glTF, VRM 1.0), or
/// turned by 180 degrees for VRM 0.x (which faces -Z). \p size pixels square. Base colour textures
/// that do not decode are drawn without, named in \p warnings.
/// \throw std::invalid_argument if size is not in [64, 4096].
GltfFaceView gltf_face_view(const GltfScene& scene, const GltfFace& face, int size,
                            std::vector<std::string>* warnings = nullptr);

}  // namespace toonface
