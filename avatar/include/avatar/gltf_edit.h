#pragma once
/// \file gltf_edit.h
/// \brief A copy of a user's glTF / VRM file with morph targets put on one of its meshes, everything
/// else kept: the JSON is edited as JSON (key order, extensions, extras, VRM blocks and unknown members
/// as they were; numbers re-printed to the same values), the binary buffer is copied byte for byte and
/// the targets appended after it. Written as binary glTF (.glb / .vrm).

#include <avatar/gltf_face.h>
#include <avatar/mesh.h>
#include <avatar/rig.h>

#include <cstdint>
#include <string>
#include <vector>

namespace toonface {

/// \brief Morph targets for one mesh of a file.
///
/// Represents: per target a name and, per primitive of the file's mesh (the file's order), POSITION
/// displacements in that primitive's own coordinates (one row per vertex of its POSITION), or an empty
/// Points for none (written as an accessor of zeros without data; so are primitives past the list's end).
struct GltfTargetEdit {
  int mesh = -1;  ///< index in the file's meshes
  std::vector<std::string> names;
  std::vector<std::vector<Points>> deltas;  ///< [target][primitive]
};

/// \brief What write_gltf_targets() did.
struct GltfEditResult {
  std::vector<std::uint8_t> bytes;  ///< the new file (binary glTF)
  int added = 0;                    ///< new targets
  int replaced = 0;                 ///< targets of the same name that were there (their index kept)
  std::size_t kept_binary = 0;      ///< bytes of the file's own binary data copied unchanged first
  std::vector<std::string>
      notes;  ///< what was changed besides the targets (merged buffers, ...), one line each
};

/// \brief The edit that puts \p world displacements of \p face (one Points of face.rest.vertex_count()
/// rows per name) on its mesh as morph targets: through gltf_face_local_deltas(), zeros on the mesh's
/// primitives that are not in the face (points, lines).
/// \throw std::invalid_argument if names and displacements differ in count or rows, or \p scene was not made
/// by load_gltf_scene() (its primitives do not say where they are in the file).
GltfTargetEdit face_target_edit(const GltfScene& scene, const GltfFace& face,
                                const std::vector<std::string>& names, const std::vector<Points>& world);

/// \brief The file \p bytes (binary or JSON glTF; \p name names it in errors; \p base_dir resolves its
/// relative URIs, "" allows none) with \p edit applied, as binary glTF.
///
/// A target whose name the mesh already has (mesh.extras.targetNames) replaces that target's POSITION
/// (its NORMAL and TANGENT deltas are dropped) and keeps its index, so VRM binds and drive maps stay
/// valid; the others are appended, with 0 added to mesh.weights and to the weights of the nodes that
/// instance the mesh, and their names to extras.targetNames (created, with "target N" for unnamed old
/// ones). Buffers: a .glb's binary chunk stays buffer 0 and its bytes come first, unchanged; other buffers
/// with data (files, data: URIs) are appended to it and their bufferViews (and EXT_meshopt_compression
/// sources) moved; meshopt fallback buffers (no data) stay as they are; images in files are embedded. Chunks
/// after the binary chunk are dropped (glTF readers ignore them).
/// \throw std::runtime_error naming the file: not glTF, a container or JSON that does not hold together,
/// a buffer that cannot be read, an edit that does not fit the mesh (primitive or vertex counts), an
/// animation of the mesh's morph weights when the target count changes, a result over 2 GiB.
GltfEditResult write_gltf_targets(const std::vector<std::uint8_t>& bytes, const std::string& name,
                                  const std::string& base_dir, const GltfTargetEdit& edit);

/// \brief As above from the file \p input, written to \p output (through a temporary file beside it).
/// \throw as above; std::runtime_error if the file cannot be read or written.
GltfEditResult write_gltf_targets(const std::string& input, const std::string& output,
                                  const GltfTargetEdit& edit);

}  // namespace toonface
