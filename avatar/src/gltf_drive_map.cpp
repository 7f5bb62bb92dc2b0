#include <avatar/gltf_drive_map.h>

#include <avatar/vrm_presets.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

namespace toonface {

namespace {

using nlohmann::json;

// A name from the file, printable on one line: control characters escaped, long names cut.
std::string printable(const std::string& s) {
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < 80; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) {
      static const char* hex = "0123456789abcdef";
      out += std::string("\\x") + hex[c >> 4] + hex[c & 15];
    } else {
      out += char(c);
    }
  }
  return out + (s.size() > 80 ? "...'" : "'");
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Levenshtein distance of two lower-cased names.
std::size_t distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// " (close: a, b)" for the candidates within a few edits of \p wanted (letter case aside) or spelling the
// same ARKit shape, else " (" + \p many + " N names, such as a, b, c)", or "" without candidates.
std::string close_names(const std::string& wanted, const std::vector<std::string>& candidates,
                        const std::string& many) {
  const std::string w = lower(wanted);
  const std::size_t limit = std::max<std::size_t>(2, w.size() / 4);
  // "MESH/TARGET": the same mesh's target spelling that shape.
  const std::size_t slash = wanted.rfind('/');
  const std::string mesh = slash == std::string::npos ? "" : wanted.substr(0, slash + 1);
  const int shape = arkit_index_any_spelling(std::string_view(wanted).substr(mesh.size()));
  std::vector<std::pair<std::size_t, std::string>> close;
  for (const std::string& c : candidates) {
    if (shape >= 0 && c.rfind(mesh, 0) == 0 && c.find('/', mesh.size()) == std::string::npos &&
        arkit_index_any_spelling(std::string_view(c).substr(mesh.size())) == shape) {
      close.emplace_back(0, c);
      continue;
    }
    const std::string l = lower(c);
    if ((l.size() > w.size() ? l.size() - w.size() : w.size() - l.size()) > limit) continue;
    if (const std::size_t d = distance(w, l); d <= limit) close.emplace_back(d, c);
  }
  std::sort(close.begin(), close.end());
  std::string out;
  for (std::size_t i = 0; i < close.size() && i < 4; ++i) out += (i ? ", " : "") + close[i].second;
  if (!out.empty()) return " (close: " + out + ")";
  if (candidates.empty()) return "";
  for (std::size_t i = 0; i < candidates.size() && i < 3; ++i) out += (i ? ", " : "") + candidates[i];
  return " (" + many + " " + std::to_string(candidates.size()) + " names, such as " + out + ")";
}

std::string mesh_name(const GltfScene& scene, int mesh) {
  const std::string& n = scene.meshes[std::size_t(mesh)].name;
  return n.empty() ? "mesh " + std::to_string(mesh) : n;
}

// What the keys of a drive map can name on one avatar.
struct Names {
  std::map<std::string, std::vector<GltfMorphRef>> bare, qualified;  // "jawOpen", "Wolf3D_Head/jawOpen"
  std::map<std::string, std::vector<int>> expressions;
  std::vector<std::string> bare_list, qualified_list, expression_list;  // for close names

  explicit Names(const GltfScene& scene) {
    for (int m = 0; m < static_cast<int>(scene.meshes.size()); ++m) {
      const std::vector<std::string>& targets = scene.meshes[std::size_t(m)].target_names;
      for (int t = 0; t < static_cast<int>(targets.size()); ++t) {
        bare[targets[std::size_t(t)]].push_back({m, t});
        qualified[mesh_name(scene, m) + "/" + targets[std::size_t(t)]].push_back({m, t});
      }
    }
    for (int e = 0; e < static_cast<int>(scene.expressions.size()); ++e)
      expressions[scene.expressions[std::size_t(e)].name].push_back(e);
    for (const auto& [n, refs] : bare) bare_list.push_back(n);
    for (const auto& [n, refs] : qualified) qualified_list.push_back(n);
    for (const auto& [n, refs] : expressions) expression_list.push_back("vrm:" + n);
  }
};

// The expressions "vrm:NAME" names: NAME exactly, else a VRM 0 preset name in any letter case ("Joy",
// "blink_l") as the loader renamed it.
const std::vector<int>* find_expressions(const Names& names, const std::string& name) {
  if (const auto it = names.expressions.find(name); it != names.expressions.end()) return &it->second;
  for (int k = 0; k < kVrmPresetCount; ++k)
    if (lower(name) == lower(vrm_preset_names()[std::size_t(k)]))
      if (const auto it = names.expressions.find(vrm1_preset_name(k)); it != names.expressions.end())
        return &it->second;
  return nullptr;
}

struct Reader {
  const std::string& file;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::runtime_error(file + ": drive map key " + printable(key) + ": " + what);
  }

  int arkit_shape(const std::string& key, const std::string& name) const {
    const int k = arkit_index_any_spelling(name);
    if (k < 0)
      fail(key, printable(name) + " is not an ARKit shape" +
                    close_names(name, {arkit_names().begin(), arkit_names().end()}, "ARKit has"));
    return k;
  }

  // What drives it: an ARKit shape, {shape: gain, ...} or null / "" / {} (nothing).
  std::vector<ArkitTerm> terms(const std::string& key, const json& value) const {
    if (value.is_null()) return {};
    if (value.is_string()) {
      const std::string& s = value.get_ref<const std::string&>();
      if (s.empty()) return {};
      return {{arkit_shape(key, s), 1.0}};
    }
    if (!value.is_object())
      fail(key,
           std::string("expected an ARKit shape name, an object of ARKit shapes and gains or null, not ") +
               value.type_name());
    std::vector<ArkitTerm> out;
    std::array<std::string, kArkitCount> seen;
    for (const auto& [name, gain] : value.items()) {
      const int k = arkit_shape(key, name);
      if (!seen[std::size_t(k)].empty())
        fail(key, printable(seen[std::size_t(k)]) + " and " + printable(name) + " are both " +
                      arkit_names()[std::size_t(k)]);
      seen[std::size_t(k)] = name;
      if (!gain.is_number()) fail(key, "the gain of " + printable(name) + " is not a number");
      const double g = gain.get<double>();
      if (!std::isfinite(g)) fail(key, "the gain of " + printable(name) + " is not finite");
      if (g != 0.0) out.push_back({k, g});
    }
    return out;
  }
};

// The file's JSON; a key given twice in one object (JSON keeps the last silently) is an error.
json parse_json(const std::string& text, const std::string& file) {
  std::vector<std::set<std::string>> seen(3);
  std::optional<std::string> twice;
  const json::parser_callback_t note_keys = [&](int depth, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start && depth + 1 < 3) seen[std::size_t(depth + 1)].clear();
    if (event == json::parse_event_t::key && depth < 3 && !twice &&
        !seen[std::size_t(depth)].insert(parsed.get<std::string>()).second)
      twice = parsed.get<std::string>();
    return true;
  };
  json j;
  try {
    j = json::parse(text, note_keys);
  } catch (const json::exception& e) {
    std::string what = e.what();
    if (const std::size_t p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw std::runtime_error(file + ": drive map is not valid JSON: " + what);
  }
  if (!j.is_object())
    throw std::runtime_error(file +
                             ": a drive map is a JSON object ({\"target\": \"arkitShape\", ...}), not " +
                             std::string(j.type_name()));
  if (twice) throw std::runtime_error(file + ": drive map key " + printable(*twice) + " is given twice");
  return j;
}

}  // namespace

GltfDriveMap parse_drive_map(const std::string& text, const std::string& name, const GltfScene& scene,
                             GltfDriveMap map) {
  const json j = parse_json(text, name);
  const Names names(scene);
  const Reader reader{name};

  // Resolve every key first: bare names (level 0), then MESH/TARGET (level 1) win for their mesh.
  std::vector<GltfDriveOverride> found[2];
  std::vector<GltfDriveOverride> expression_keys;
  for (const auto& [key, value] : j.items()) {
    if (key.rfind("//", 0) == 0) continue;
    GltfDriveOverride o;
    o.key = key;
    if (key.rfind("vrm:", 0) == 0) {
      const std::vector<int>* e = find_expressions(names, key.substr(4));
      if (!e)
        reader.fail(key, names.expression_list.empty()
                             ? "this avatar has no VRM expressions"
                             : "no VRM expression of that name on this avatar" +
                                   close_names(key, names.expression_list, "it has"));
      o.expressions = *e;
      o.terms = reader.terms(key, value);
      expression_keys.push_back(std::move(o));
      continue;
    }
    int level = 0;
    if (const auto it = names.bare.find(key); it != names.bare.end()) {
      o.targets = it->second;
    } else if (const auto q = names.qualified.find(key); q != names.qualified.end()) {
      o.targets = q->second, level = 1;
    } else {
      const bool qualified = key.find('/') != std::string::npos;
      std::string hint;
      if (find_expressions(names, key))
        hint = "; the VRM expression is " + printable("vrm:" + key);
      else if (lower(key).rfind("vrm", 0) == 0)
        hint = "; VRM expressions are \"vrm:NAME\"";
      reader.fail(key, std::string(names.bare_list.empty() ? "this avatar has no morph targets"
                                   : qualified ? "no mesh/morph target of that name on this avatar"
                                               : "no morph target of that name on this avatar") +
                           close_names(key, qualified ? names.qualified_list : names.bare_list, "it has") +
                           hint);
    }
    o.terms = reader.terms(key, value);
    found[level].push_back(std::move(o));
  }

  // Two keys for one expression ("vrm:Joy" and "vrm:happy") would silently depend on their order.
  std::map<int, std::string> expression_key;
  for (const GltfDriveOverride& o : expression_keys)
    for (int e : o.expressions)
      if (const auto [it, added] = expression_key.emplace(e, o.key); !added)
        reader.fail(o.key, "sets expression " + printable(scene.expressions[std::size_t(e)].name) + " as " +
                               printable(it->second) + " does");
  // A mesh's own key takes its target from the bare name's key.
  for (const GltfDriveOverride& q : found[1])
    for (GltfDriveOverride& b : found[0])
      std::erase_if(b.targets, [&](const GltfMorphRef& r) {
        return std::find(q.targets.begin(), q.targets.end(), r) != q.targets.end();
      });

  for (int level = 0; level < 2; ++level)
    for (GltfDriveOverride& o : found[level]) {
      for (const GltfMorphRef& r : o.targets) {
        const auto it = std::find_if(map.morphs.begin(), map.morphs.end(),
                                     [&](const GltfMorphDrive& d) { return d.target == r; });
        if (it != map.morphs.end())
          it->terms = o.terms;
        else
          map.morphs.push_back({r, o.terms});
      }
      map.overrides.push_back(std::move(o));
    }
  for (GltfDriveOverride& o : expression_keys) {
    for (int e : o.expressions) {
      const auto it = std::find_if(map.expressions.begin(), map.expressions.end(),
                                   [&](const GltfExpressionDrive& d) { return d.expression == e; });
      if (it != map.expressions.end())
        it->preset = -1, it->terms = o.terms;
      else
        map.expressions.push_back({e, -1, o.terms});
    }
    map.overrides.push_back(std::move(o));
  }
  map.user_map = name;
  map.undriven = undriven_targets(scene, map);
  return map;
}

GltfDriveMap load_drive_map(const std::string& path, const GltfScene& scene, GltfDriveMap automatic) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read the drive map");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path + ": cannot read the drive map");
  return parse_drive_map(text.str(), path, scene, std::move(automatic));
}

}  // namespace toonface
