#pragma once
/// \file gltf_scene.h
/// \brief A user's avatar file (glTF 2.0 .glb/.gltf, VRM 0.x and 1.0 .vrm) as plain data: the default
/// scene's nodes, every triangle primitive with its morph targets and skin, materials, images (still
/// encoded), the humanoid bones toonface drives and the VRM expressions.

#include <avatar/mesh.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace toonface {

/// \brief One node of the scene graph. world = parent's world * local (TRS or matrix).
struct GltfNode {
  std::string name;
  int parent = -1;  ///< index in GltfScene::nodes, -1 for a root of the default scene
  Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d world = Eigen::Matrix4d::Identity();
  int mesh = -1;  ///< index in GltfScene::meshes, or -1
  int skin = -1;  ///< index in GltfScene::skins, or -1
};

/// \brief A mesh: its name and the names of its morph targets (extras.targetNames, else "target N").
struct GltfMesh {
  std::string name;
  std::vector<std::string> target_names;
};

/// \brief One morph target of a primitive: POSITION deltas (vertices x 3), NORMAL deltas or empty.
struct GltfMorphTarget {
  Points positions;
  Points normals;
};

/// \brief A triangle primitive instanced by a node, in the mesh's own coordinates.
struct GltfPrimitive {
  int node = -1;       ///< the node that instances it (its world matrix, or its skin, places it)
  int mesh = -1;       ///< index in GltfScene::meshes
  int primitive = -1;  ///< index in the file's mesh.primitives (points and lines are skipped, so not k)
  int material = -1;   ///< index in GltfScene::materials, or -1 (the default material)
  Points positions;    ///< n x 3
  Points normals;      ///< n x 3 or empty
  TexCoords uvs;       ///< TEXCOORD_0, n x 2 or empty
  Triangles triangles;
  Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor> joints;  ///< JOINTS_0 (skin joint slots) or empty
  Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> weights;  ///< WEIGHTS_0 or empty
  std::vector<GltfMorphTarget> targets;                               ///< as many as the mesh's target_names
};

/// \brief A skin: joint nodes and their inverse bind matrices (identity when the file has none).
struct GltfSkin {
  std::string name;
  std::vector<int> joints;  ///< node indices
  std::vector<Eigen::Matrix4d> inverse_bind;
};

enum class GltfAlphaMode { opaque, mask, blend };

/// \brief MToon's main parameters (VRM 1.0 VRMC_materials_mtoon, or VRM 0.x's materialProperties),
/// approximated: the lit colour is the base colour, the shadow side shade_color times the base colour
/// texture, blended by linearstep(shade_lo, shade_hi, n.l); an outline of width outline_width (metres,
/// or of the screen's height when outline_screen) in outline_color.
struct GltfMtoon {
  Eigen::Vector3d shade_color{0, 0, 0};    ///< linear RGB
  double shade_lo = -0.1, shade_hi = 0.1;  ///< MToon 1.0's -1 + toony - shift, 1 - toony - shift
  double outline_width = 0;
  bool outline_screen = false;
  Eigen::Vector3d outline_color{0, 0, 0};  ///< linear RGB
  /// UV animation, per second: a scroll (glTF's uv units) and turns about (0.5, 0.5), as UniVRM does it
  /// in glTF's uv frame (v down); the mask texture is not read.
  Eigen::Vector2d uv_scroll{0, 0};
  double uv_turns = 0;
};

/// \brief The parts of a material toonface draws.
struct GltfMaterial {
  std::string name;
  Eigen::Vector4d base_color{1, 1, 1, 1};  ///< linear RGBA factor
  int base_color_image = -1;               ///< index in GltfScene::images, or -1
  int base_color_uv_set = 0;               ///< TEXCOORD_n of the base colour texture
  bool wrap_repeat = true;                 ///< REPEAT (else clamped or mirrored: see warnings)
  GltfAlphaMode alpha_mode = GltfAlphaMode::opaque;
  double alpha_cutoff = 0.5;
  bool double_sided = false;
  Eigen::Vector3d emissive{0, 0, 0};
  bool unlit = false;       ///< KHR_materials_unlit
  bool mtoon = false;       ///< VRM MToon (VRMC_materials_mtoon or VRM 0.x materialProperties)
  GltfMtoon mtoon_shading;  ///< when mtoon
  /// KHR_texture_transform of the base colour texture: uv' = offset + R(rotation) (scale * uv)
  Eigen::Vector2d uv_offset{0, 0};
  Eigen::Vector2d uv_scale{1, 1};
  double uv_rotation = 0.0;  ///< radians
};

/// \brief An image as stored in the file (PNG, JPEG, WebP ...), not decoded.
struct GltfImage {
  std::string name;
  std::string mime_type;
  std::vector<std::uint8_t> bytes;
};

/// \brief The bones toonface drives, as node indices (-1 where the avatar has none).
struct HumanoidBones {
  int head = -1;
  int neck = -1;
  int left_eye = -1;
  int right_eye = -1;
  int left_upper_arm = -1;  ///< for lowering a T-pose's arms
  int right_upper_arm = -1;
  std::string source;  ///< "VRMC_vrm", "VRM" (0.x), "names" (Head, Neck, LeftEye, RightEye) or ""
};

/// \brief A VRM expression (1.0) or blend shape group (0.x), weights in [0, 1].
struct VrmExpression {
  struct Bind {
    int mesh = -1;    ///< index in GltfScene::meshes
    int target = -1;  ///< morph target of that mesh
    double weight = 1.0;
  };
  std::string name;  ///< the preset ("happy", "blink", "aa"; 0.x presets mapped to 1.0 names) or custom name
  bool preset = false;
  bool is_binary = false;
  std::string override_blink = "none", override_look_at = "none", override_mouth = "none";
  std::vector<Bind> binds;
  /// A material's base colour UV transform at weight 1 (see vrm_expressions.h for how weights mix).
  struct TextureTransformBind {
    int material = -1;
    Eigen::Vector2d scale{1, 1};
    Eigen::Vector2d offset{0, 0};
  };
  std::vector<TextureTransformBind> texture_transforms;
  int material_color_binds = 0;  ///< counted; not applied yet
};

/// \brief Everything load_gltf_scene() found.
struct GltfScene {
  std::string path;
  std::string generator;
  std::string vrm;  ///< "1.0", "0.x" or "" (plain glTF)
  std::vector<GltfNode> nodes;
  std::vector<int> node_order;  ///< the default scene's nodes, parents before children (world matrices set)
  std::vector<GltfMesh> meshes;
  std::vector<GltfPrimitive> primitives;
  std::vector<GltfSkin> skins;
  std::vector<GltfMaterial> materials;
  std::vector<GltfImage> images;
  HumanoidBones bones;
  std::vector<VrmExpression> expressions;
  std::string look_at_type;  ///< VRM lookAt: "bone", "expression" or ""
  std::vector<std::string> extensions_used, extensions_required;
  std::vector<std::string> warnings;  ///< what was found but is not supported (one line each)
};

/// \brief Loads \p path (.glb, .vrm: binary glTF; .gltf: JSON with external or data: URIs relative to
/// the file).
/// Ensures: every primitive of every mesh instanced in the default scene (else scene 0, else every
/// root) with mode TRIANGLES, STRIP or FAN as a triangle list with indices in range; attribute counts
/// equal; skins' joints and inverse bind matrices consistent; VRM 0.x weights (0-100) scaled to [0, 1];
/// unsupported parts listed in warnings.
/// \throw std::runtime_error naming the file and the part: no file, not glTF (bad magic, truncated,
/// bad JSON), an accessor past its buffer, an index or joint out of range, a required extension that is
/// not supported, no triangle primitive.
GltfScene load_gltf_scene(const std::string& path);

/// \brief As load_gltf_scene(), from bytes in memory (binary glTF when they start with "glTF", else
/// JSON); \p name names them in errors, \p base_dir resolves relative URIs ("" allows none).
GltfScene load_gltf_scene(const std::vector<std::uint8_t>& bytes, const std::string& name,
                          const std::string& base_dir);

/// \brief True for the extensions load_gltf_scene() accepts in extensionsRequired.
bool gltf_extension_supported(const std::string& extension);

}  // namespace toonface
