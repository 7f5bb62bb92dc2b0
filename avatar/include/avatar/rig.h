#pragma once
/// \file rig.h
/// \brief Blendshape rigs (paper Eq. 13-14: V = V0 + sum_i beta_i dV_i) and identity models.

#include <avatar/mesh.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace toonface {

/// \brief An RGBA8 image (row 0 at the top), e.g. an avatar's diffuse texture.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  ///< width * height * 4
  bool empty() const { return width == 0 || height == 0; }
};

/// \brief Named shape offsets on one mesh: shape i's positions are base + deltas[i].
struct ShapeSet {
  std::vector<std::string> names;
  std::vector<Points> deltas;  ///< each vertex_count x 3
  int size() const { return static_cast<int>(names.size()); }
  /// Index of \p name, or -1.
  int find(const std::string& name) const;
};

/// \brief A blendshape rig: a neutral mesh, expression deltas, optional identity deltas (a linear
/// morphable model such as ICT-FaceKit), the 68 landmark vertices, an optional texture.
///
/// Requires: every delta has neutral.vertex_count() rows; landmarks are neutral.features.
/// Ensures: evaluate() with all weights 0 returns neutral.positions exactly.
struct BlendshapeRig {
  std::string name;      ///< e.g. "ict", "jeeliz:boy", "builtin-human"
  Mesh neutral;          ///< neutral.features holds the 68 iBUG landmark vertices (or empty)
  ShapeSet expressions;  ///< named with ARKit names where known
  ShapeSet identities;   ///< identity modes (empty for cartoon rigs)
  Image texture;         ///< empty when the asset has none

  int vertex_count() const { return neutral.vertex_count(); }
  /// \brief V0 + sum beta_i dV_i. \pre weights.size() == expressions.size().
  Points evaluate(const Eigen::VectorXd& weights) const;
  /// \brief V0 + sum alpha_k identity_k + sum beta_i dV_i.
  Points evaluate(const Eigen::VectorXd& identity, const Eigen::VectorXd& weights) const;
};

/// \brief Checks the BlendshapeRig invariants. \throw std::invalid_argument naming what is wrong.
void validate(const BlendshapeRig& rig);

/// \brief Loads the ICT-FaceKit pack from its folder: head_skin.obj, head_skin_shapes.bin (identity and
/// expression deltas) and landmarks_ibug68.txt. Expressions keep ICT's ARKit-style names.
/// \throw std::runtime_error for missing/corrupt files (wrong magic, counts, truncated).
BlendshapeRig load_ict_pack(const std::string& folder);

/// \brief Loads a jeeliz-style set: base.obj (faces, UVs) and morph_0..morph_k.obj (positions only),
/// diffuse_*.png as texture if present. Names are jeeliz's (smileRight, ...); see jeeliz_to_arkit().
/// Left and right are the character's own (the head looks along +z, y up, so its left is +x): the sets
/// do not agree on this for the brows (faceCustom11_v0 and the animals' morph_2 moves the -x brow, the
/// boy's the +x brow), so a left/right pair whose two shapes each move the other side than their names
/// say is swapped (see jeeliz_sides_swapped()).
/// \throw std::runtime_error for missing files or morphs with other vertex counts.
BlendshapeRig load_jeeliz_set(const std::string& folder);

/// \brief The left/right pairs of \p rig's expressions (by jeeliz name) whose shapes each move the other
/// side of the face than their names say (displacement-weighted mean x against the middle of the
/// neutral's bounding box), as (left shape, right shape) indices. load_jeeliz_set() swaps these.
std::vector<std::pair<int, int>> jeeliz_sides_swapped(const BlendshapeRig& rig);

/// \brief The eleven jeeliz blendshape names in file order (morph_0 .. morph_10).
const std::vector<std::string>& jeeliz_names();

/// \brief The nearest ARKit name(s) of each jeeliz shape (../shared/data/README.md's table) as
/// (jeeliz index, ARKit name as in arkit_names(), gain) triples; several ARKit shapes may drive one
/// jeeliz shape.
struct ArkitDrive {
  int jeeliz_index;
  std::string arkit_name;
  double gain;
};
const std::vector<ArkitDrive>& jeeliz_from_arkit();

/// \brief Reads an image file (PNG/JPEG) into RGBA8. \throw std::runtime_error if unreadable.
Image read_image(const std::string& path);

}  // namespace toonface
