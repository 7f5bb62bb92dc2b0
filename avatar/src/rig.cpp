#include <avatar/mesh_io.h>
#include <avatar/rig.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#define STB_IMAGE_IMPLEMENTATION
#define STBI_FAILURE_USERMSG
#include <stb_image.h>

namespace fs = std::filesystem;

namespace toonface {

int ShapeSet::find(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

Points BlendshapeRig::evaluate(const Eigen::VectorXd& weights) const {
  if (weights.size() != expressions.size())
    throw std::invalid_argument("rig '" + name + "' has " + std::to_string(expressions.size()) +
                                " expressions, got " + std::to_string(weights.size()) + " weights");
  Points out = neutral.positions;
  for (int i = 0; i < expressions.size(); ++i)
    if (weights[i] != 0.0) out += weights[i] * expressions.deltas[i];
  return out;
}

Points BlendshapeRig::evaluate(const Eigen::VectorXd& identity, const Eigen::VectorXd& weights) const {
  if (identity.size() > identities.size())
    throw std::invalid_argument("rig '" + name + "' has " + std::to_string(identities.size()) +
                                " identity modes, got " + std::to_string(identity.size()) + " coefficients");
  Points out = evaluate(weights);
  for (int k = 0; k < identity.size(); ++k)
    if (identity[k] != 0.0) out += identity[k] * identities.deltas[k];
  return out;
}

void validate(const BlendshapeRig& rig) {
  validate(rig.neutral, "rig '" + rig.name + "' neutral");
  const auto n = rig.neutral.positions.rows();
  for (const ShapeSet* set : {&rig.expressions, &rig.identities}) {
    if (set->names.size() != set->deltas.size())
      throw std::invalid_argument("rig '" + rig.name + "': shape names and deltas differ in count");
    for (int i = 0; i < set->size(); ++i) {
      if (set->deltas[i].rows() != n)
        throw std::invalid_argument("rig '" + rig.name + "': shape '" + set->names[i] + "' has " +
                                    std::to_string(set->deltas[i].rows()) + " vertices, the neutral has " +
                                    std::to_string(n));
      if (!set->deltas[i].allFinite())
        throw std::invalid_argument("rig '" + rig.name + "': shape '" + set->names[i] + "' has NaN offsets");
    }
  }
  if (!rig.texture.empty() &&
      rig.texture.rgba.size() != static_cast<size_t>(rig.texture.width) * rig.texture.height * 4)
    throw std::invalid_argument("rig '" + rig.name + "': texture size mismatch");
}

namespace {

void require_file(const fs::path& p, const std::string& what) {
  if (!fs::exists(p)) throw std::runtime_error(what + ": missing file '" + p.string() + "'");
}

}  // namespace

BlendshapeRig load_ict_pack(const std::string& folder) {
  const fs::path dir(folder);
  const fs::path obj = dir / "head_skin.obj", bin = dir / "head_skin_shapes.bin",
                 lm = dir / "landmarks_ibug68.txt";
  for (const auto& p : {obj, bin, lm}) require_file(p, "ICT-FaceKit pack");
  BlendshapeRig rig;
  rig.name = "ict";
  rig.neutral = read_mesh(obj.string());
  std::ifstream in(bin, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + bin.string() + "'");
  auto fail = [&](const std::string& why) { throw std::runtime_error(bin.string() + ": " + why); };
  char magic[4];
  std::uint32_t header[3];
  in.read(magic, 4);
  in.read(reinterpret_cast<char*>(header), sizeof header);
  if (!in || std::memcmp(magic, "ICTB", 4) != 0) fail("not an ICT shapes file (bad magic)");
  const std::uint32_t version = header[0], nverts = header[1], nshapes = header[2];
  if (version != 1) fail("unsupported version " + std::to_string(version));
  if (nverts != static_cast<std::uint32_t>(rig.neutral.vertex_count()))
    fail(std::to_string(nverts) + " vertices, but head_skin.obj has " +
         std::to_string(rig.neutral.vertex_count()));
  if (nshapes == 0 || nshapes > 10000) fail("implausible shape count " + std::to_string(nshapes));
  const auto expected = 16 + 32ull * nshapes + 12ull * nverts * (1 + nshapes);
  if (fs::file_size(bin) != expected)
    fail("size " + std::to_string(fs::file_size(bin)) + " bytes, expected " + std::to_string(expected) +
         " (truncated?)");
  std::vector<std::string> names(nshapes);
  for (auto& name : names) {
    char buf[33] = {0};
    in.read(buf, 32);
    name = buf;
  }
  std::vector<float> block(3ull * nverts);
  auto read_points = [&]() {
    in.read(reinterpret_cast<char*>(block.data()),
            static_cast<std::streamsize>(block.size() * sizeof(float)));
    if (!in) fail("truncated");
    Points p(nverts, 3);
    for (std::uint32_t v = 0; v < nverts; ++v)
      for (int k = 0; k < 3; ++k) p(v, k) = block[3ull * v + k];
    if (!p.allFinite()) fail("NaN in shape data");
    return p;
  };
  Points neutral = read_points();
  // The binary's neutral is authoritative (float32 like the deltas); the OBJ gives the faces.
  rig.neutral.positions = neutral;
  for (std::uint32_t s = 0; s < nshapes; ++s) {
    Points d = read_points();
    ShapeSet& set = names[s].rfind("identity", 0) == 0 ? rig.identities : rig.expressions;
    set.names.push_back(names[s]);
    set.deltas.push_back(std::move(d));
  }
  rig.neutral.features = read_landmarks(lm.string());
  if (rig.neutral.features.size() != 68)
    throw std::runtime_error(lm.string() + ": expected 68 landmarks, got " +
                             std::to_string(rig.neutral.features.size()));
  check_landmarks(rig.neutral.features, rig.neutral.vertex_count(), lm.string());
  validate(rig);
  return rig;
}

const std::vector<std::string>& jeeliz_names() {
  static const std::vector<std::string> names = {
      "smileRight", "smileLeft",  "eyeBrowLeftDown", "eyeBrowRightDown", "eyeBrowLeftUp", "eyeBrowRightUp",
      "mouthOpen",  "mouthRound", "eyeRightClose",   "eyeLeftClose",     "mouthNasty"};
  return names;
}

const std::vector<ArkitDrive>& jeeliz_from_arkit() {
  // ../shared/data/README.md's table; left/right are the character's own on both sides.
  // ARKit's own names (arkit_names()): ARKit has one browInnerUp for both sides.
  static const std::vector<ArkitDrive> drives = {
      {0, "mouthSmileRight", 1.0}, {1, "mouthSmileLeft", 1.0},    {2, "browDownLeft", 1.0},
      {3, "browDownRight", 1.0},   {4, "browInnerUp", 0.5},       {4, "browOuterUpLeft", 0.5},
      {5, "browInnerUp", 0.5},     {5, "browOuterUpRight", 0.5},  {6, "jawOpen", 1.0},
      {7, "mouthFunnel", 0.5},     {7, "mouthPucker", 0.5},       {8, "eyeBlinkRight", 1.0},
      {9, "eyeBlinkLeft", 1.0},    {10, "mouthUpperUpLeft", 0.5}, {10, "mouthUpperUpRight", 0.5}};
  return drives;
}

std::vector<std::pair<int, int>> jeeliz_sides_swapped(const BlendshapeRig& rig) {
  const double middle = bounding_box(rig.neutral.positions).center().x();
  // Displacement-weighted mean x of a shape, relative to the middle (0 for a shape without motion).
  auto side = [&](int i) {
    const Eigen::VectorXd w = rig.expressions.deltas[i].rowwise().norm();
    const double total = w.sum();
    return total > 0 ? (w.dot(rig.neutral.positions.col(0)) / total - middle) : 0.0;
  };
  std::vector<std::pair<int, int>> swapped;
  for (const std::string& left : rig.expressions.names) {
    const size_t at = left.find("Left");
    if (at == std::string::npos) continue;
    const std::string right = std::string(left).replace(at, 4, "Right");
    const int l = rig.expressions.find(left), r = rig.expressions.find(right);
    if (r >= 0 && side(l) < 0 && side(r) > 0) swapped.push_back({l, r});
  }
  return swapped;
}

BlendshapeRig load_jeeliz_set(const std::string& folder) {
  const fs::path dir(folder);
  require_file(dir / "base.obj", "jeeliz set");
  BlendshapeRig rig;
  rig.name = "jeeliz:" + dir.filename().string();
  if (rig.name == "jeeliz:") rig.name = "jeeliz:" + dir.parent_path().filename().string();
  rig.neutral = read_mesh((dir / "base.obj").string());
  const auto& names = jeeliz_names();
  for (size_t k = 0; k < names.size(); ++k) {
    fs::path morph = dir / ("morph_" + std::to_string(k) + ".obj");
    if (!fs::exists(morph)) {
      if (k == 0) throw std::runtime_error("jeeliz set '" + folder + "': missing morph_0.obj");
      break;
    }
    Points p = read_obj_positions(morph.string());
    if (p.rows() != rig.neutral.positions.rows())
      throw std::runtime_error(morph.string() + ": " + std::to_string(p.rows()) + " vertices, base.obj has " +
                               std::to_string(rig.neutral.positions.rows()));
    rig.expressions.names.push_back(names[k]);
    rig.expressions.deltas.push_back(p - rig.neutral.positions);
  }
  for (const auto& [l, r] : jeeliz_sides_swapped(rig))
    std::swap(rig.expressions.deltas[l], rig.expressions.deltas[r]);
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::string file = entry.path().filename().string();
    if (file.rfind("diffuse", 0) == 0) {
      rig.texture = read_image(entry.path().string());
      break;
    }
  }
  validate(rig);
  return rig;
}

Image read_image(const std::string& path) {
  if (!fs::exists(path)) throw std::runtime_error("cannot read image '" + path + "': no such file");
  int w = 0, h = 0, c = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &c, 4);
  if (!data) throw std::runtime_error("cannot read image '" + path + "': " + stbi_failure_reason());
  Image img;
  img.width = w;
  img.height = h;
  img.rgba.assign(data, data + static_cast<size_t>(w) * h * 4);
  stbi_image_free(data);
  return img;
}

}  // namespace toonface
