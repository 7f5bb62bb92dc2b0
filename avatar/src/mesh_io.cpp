#include <avatar/mesh_io.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace toonface {

namespace {

std::string read_file(const std::string& path) {
  if (!std::filesystem::exists(path)) throw std::runtime_error("cannot read '" + path + "': no such file");
  if (std::filesystem::is_directory(path))
    throw std::runtime_error("cannot read '" + path + "': is a folder");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "': permission denied or unreadable");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read '" + path + "': read error");
  return ss.str();
}

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// A cursor over one line of text with number parsing that reports where it failed.
struct LineReader {
  std::string_view s;
  size_t pos = 0;
  void skip_space() {
    while (pos < s.size() && (s[pos] == ' ' || s[pos] == '\t' || s[pos] == '\r')) ++pos;
  }
  bool at_end() {
    skip_space();
    return pos >= s.size();
  }
  std::string_view token() {
    skip_space();
    size_t b = pos;
    while (pos < s.size() && s[pos] != ' ' && s[pos] != '\t' && s[pos] != '\r') ++pos;
    return s.substr(b, pos - b);
  }
};

bool parse_double(std::string_view t, double& out) {
  if (t.empty()) return false;
  if (t.front() == '+') t.remove_prefix(1);
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  if (ec == std::errc::result_out_of_range && p == t.data() + t.size()) {
    // from_chars leaves out unset: strtod gives +-HUGE_VAL (infinity) on overflow, 0 on underflow.
    out = std::strtod(std::string(t).c_str(), nullptr);
    return true;
  }
  return ec == std::errc() && p == t.data() + t.size();
}

bool parse_int(std::string_view t, long& out) {
  if (t.empty()) return false;
  if (t.front() == '+') t.remove_prefix(1);
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  return ec == std::errc() && p == t.data() + t.size();
}

[[noreturn]] void obj_error(const std::string& name, long line, const std::string& why) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": " + why);
}

}  // namespace

Mesh parse_obj(const std::string& text, const std::string& name) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector2d> vt;
  std::vector<Eigen::Vector3i> tris;
  std::vector<int> vertex_uv;  // vt index per vertex, -1 unset (first one seen is kept)
  std::vector<long> poly_v, poly_t;
  long line_no = 0;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    ++line_no;
    LineReader r{std::string_view(text).substr(begin, end - begin)};
    begin = end + 1;
    std::string_view key = r.token();
    if (key.empty() || key[0] == '#') continue;
    if (key == "v") {
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k)
        if (!parse_double(r.token(), p[k])) obj_error(name, line_no, "malformed vertex position");
      if (!p.allFinite())
        obj_error(name, line_no,
                  "vertex " + std::to_string(v.size() + 1) + " has a NaN or infinite coordinate");
      v.push_back(p);
    } else if (key == "vt") {
      Eigen::Vector2d t;
      for (int k = 0; k < 2; ++k)
        if (!parse_double(r.token(), t[k])) obj_error(name, line_no, "malformed texture coordinate");
      if (!t.allFinite()) obj_error(name, line_no, "texture coordinate with NaN or infinity");
      vt.push_back(t);
    } else if (key == "f") {
      poly_v.clear();
      poly_t.clear();
      while (!r.at_end()) {
        std::string_view tok = r.token();
        size_t slash = tok.find('/');
        long vi = 0, ti = 0;
        if (!parse_int(tok.substr(0, slash), vi) || vi == 0)
          obj_error(name, line_no, "malformed face index '" + std::string(tok) + "'");
        if (vi < 0) vi += static_cast<long>(v.size()) + 1;  // relative index
        if (vi < 1 || vi > static_cast<long>(v.size()))
          obj_error(name, line_no,
                    "face uses vertex " + std::string(tok.substr(0, slash)) + ", out of range (" +
                        std::to_string(v.size()) + " vertices so far)");
        if (slash != std::string_view::npos) {
          std::string_view rest = tok.substr(slash + 1);
          std::string_view ts = rest.substr(0, rest.find('/'));
          if (!ts.empty()) {
            if (!parse_int(ts, ti) || ti == 0)
              obj_error(name, line_no, "malformed texture index '" + std::string(tok) + "'");
            if (ti < 0) ti += static_cast<long>(vt.size()) + 1;
            if (ti < 1 || ti > static_cast<long>(vt.size()))
              obj_error(name, line_no, "face uses texture coordinate out of range");
          }
        }
        poly_v.push_back(vi - 1);
        poly_t.push_back(ti - 1);
      }
      if (poly_v.size() < 3) obj_error(name, line_no, "face with fewer than 3 vertices");
      for (size_t k = 0; k < poly_v.size(); ++k) {
        if (vertex_uv.size() < v.size()) vertex_uv.resize(v.size(), -1);
        if (poly_t[k] >= 0 && vertex_uv[poly_v[k]] < 0) vertex_uv[poly_v[k]] = static_cast<int>(poly_t[k]);
      }
      for (size_t k = 1; k + 1 < poly_v.size(); ++k)  // fan triangulation
        tris.emplace_back(static_cast<int>(poly_v[0]), static_cast<int>(poly_v[k]),
                          static_cast<int>(poly_v[k + 1]));
    }
    // Other statements (vn, g, o, s, usemtl, mtllib, l, p) carry nothing we use.
  }
  if (v.empty()) throw std::runtime_error(name + ": no vertices");
  if (tris.empty()) throw std::runtime_error(name + ": no faces");
  Mesh mesh;
  mesh.positions.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) mesh.positions.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  mesh.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i)
    mesh.triangles.row(static_cast<Eigen::Index>(i)) = tris[i].transpose();
  vertex_uv.resize(v.size(), -1);
  // UVs are kept when the faces give one to every vertex that faces use.
  bool all_uv = !vt.empty();
  std::vector<char> used(v.size(), 0);
  for (auto& t : tris)
    for (int k = 0; k < 3; ++k) used[t[k]] = 1;
  for (size_t i = 0; i < v.size() && all_uv; ++i)
    if (used[i] && vertex_uv[i] < 0) all_uv = false;
  if (all_uv) {
    mesh.uvs = TexCoords::Zero(mesh.positions.rows(), 2);
    for (size_t i = 0; i < v.size(); ++i)
      if (vertex_uv[i] >= 0) mesh.uvs.row(static_cast<Eigen::Index>(i)) = vt[vertex_uv[i]].transpose();
  }
  return mesh;
}

namespace {

// PLY: ASCII or binary little-endian; vertex x y z (float/double), optional u v / s t / texture_u
// texture_v; face list of vertex indices.
Mesh parse_ply(const std::string& data, const std::string& name) {
  auto fail = [&](const std::string& why) -> void { throw std::runtime_error(name + ": " + why); };
  size_t header_end = data.find("end_header");
  if (data.compare(0, 3, "ply") != 0 || header_end == std::string::npos) fail("not a PLY file (no header)");
  size_t body = data.find('\n', header_end);
  if (body == std::string::npos) fail("PLY header not terminated");
  ++body;
  std::istringstream header(data.substr(0, header_end));
  std::string line, format;
  struct Property {
    std::string name, type, count_type;
    bool list = false;
  };
  struct Element {
    std::string name;
    long count = 0;
    std::vector<Property> props;
  };
  std::vector<Element> elements;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format")
      ls >> format;
    else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0 || e.count > 100'000'000) fail("bad element line '" + line + "'");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) fail("property before element");
      Property p;
      ls >> p.type;
      if (p.type == "list") {
        p.list = true;
        ls >> p.count_type >> p.type;
      }
      ls >> p.name;
      elements.back().props.push_back(p);
    }
  }
  if (format != "ascii" && format != "binary_little_endian") fail("unsupported PLY format '" + format + "'");
  const bool ascii = format == "ascii";
  // Every item takes at least one byte per property: a count the data cannot hold is a corrupt header
  // (and would otherwise loop, or allocate, per claimed item).
  for (const Element& e : elements)
    if (e.count > 0 && e.props.empty())
      fail("element '" + e.name + "' has items but no properties");
    else if (static_cast<double>(e.count) * static_cast<double>(e.props.size()) >
             static_cast<double>(data.size() - body))
      fail("element '" + e.name + "' claims " + std::to_string(e.count) + " items, more than the data holds");
  size_t pos = body;
  std::istringstream text(ascii ? data.substr(body) : std::string());
  auto type_size = [&](const std::string& t) -> size_t {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32")
      return 4;
    if (t == "double" || t == "float64") return 8;
    throw std::runtime_error(name + ": unknown PLY type '" + t + "'");
  };
  auto read_value = [&](const std::string& t) -> double {
    if (ascii) {
      double x;
      if (!(text >> x)) throw std::runtime_error(name + ": PLY data ends early or is malformed");
      return x;
    }
    size_t sz = type_size(t);
    if (pos + sz > data.size()) throw std::runtime_error(name + ": PLY data truncated");
    const char* p = data.data() + pos;
    pos += sz;
    if (t == "char" || t == "int8") return static_cast<double>(*reinterpret_cast<const std::int8_t*>(p));
    if (t == "uchar" || t == "uint8") return static_cast<double>(*reinterpret_cast<const std::uint8_t*>(p));
    std::int16_t i16;
    std::uint16_t u16;
    std::int32_t i32;
    std::uint32_t u32;
    float f;
    double d;
    if (t == "short" || t == "int16") {
      std::memcpy(&i16, p, 2);
      return i16;
    }
    if (t == "ushort" || t == "uint16") {
      std::memcpy(&u16, p, 2);
      return u16;
    }
    if (t == "int" || t == "int32") {
      std::memcpy(&i32, p, 4);
      return i32;
    }
    if (t == "uint" || t == "uint32") {
      std::memcpy(&u32, p, 4);
      return u32;
    }
    if (t == "float" || t == "float32") {
      std::memcpy(&f, p, 4);
      return f;
    }
    std::memcpy(&d, p, 8);
    return d;
  };
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector2d> uv;
  std::vector<Eigen::Vector3i> tris;
  for (const Element& e : elements) {
    for (long i = 0; i < e.count; ++i) {
      Eigen::Vector3d p(0, 0, 0);
      Eigen::Vector2d t(0, 0);
      bool has_t = false;
      for (const Property& prop : e.props) {
        if (prop.list) {
          double c = read_value(prop.count_type);
          if (!(c >= 0 && c <= 1000)) fail("bad face size");  // also rejects NaN
          std::vector<double> values(static_cast<size_t>(c));
          for (double& x : values) x = read_value(prop.type);
          if (e.name == "face" && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
            std::vector<long> idx(values.size());
            for (size_t k = 0; k < values.size(); ++k) {
              // Range-checked as a double first: a NaN or huge value must not reach the cast.
              if (!(values[k] >= 0 && values[k] < static_cast<double>(v.size()))) {
                char value[32];
                std::snprintf(value, sizeof value, "%g", values[k]);
                fail("face uses vertex " + std::string(value) + ", out of range (" +
                     std::to_string(v.size()) + " vertices)");
              }
              idx[k] = static_cast<long>(values[k]);
            }
            if (idx.size() < 3) fail("face with fewer than 3 vertices");
            for (size_t k = 1; k + 1 < idx.size(); ++k)
              tris.emplace_back(static_cast<int>(idx[0]), static_cast<int>(idx[k]),
                                static_cast<int>(idx[k + 1]));
          }
        } else {
          double x = read_value(prop.type);
          if (e.name != "vertex") continue;
          if (prop.name == "x")
            p.x() = x;
          else if (prop.name == "y")
            p.y() = x;
          else if (prop.name == "z")
            p.z() = x;
          else if (prop.name == "u" || prop.name == "s" || prop.name == "texture_u") {
            t.x() = x;
            has_t = true;
          } else if (prop.name == "v" || prop.name == "t" || prop.name == "texture_v") {
            t.y() = x;
            has_t = true;
          }
        }
      }
      if (e.name == "vertex") {
        if (!p.allFinite()) fail("vertex " + std::to_string(v.size()) + " has a NaN or infinite coordinate");
        v.push_back(p);
        if (has_t) uv.push_back(t);
      }
    }
  }
  if (v.empty()) fail("no vertices");
  if (tris.empty()) fail("no faces");
  Mesh mesh;
  mesh.positions.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) mesh.positions.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  mesh.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i)
    mesh.triangles.row(static_cast<Eigen::Index>(i)) = tris[i].transpose();
  if (uv.size() == v.size()) {
    mesh.uvs.resize(mesh.positions.rows(), 2);
    for (size_t i = 0; i < uv.size(); ++i) mesh.uvs.row(static_cast<Eigen::Index>(i)) = uv[i].transpose();
  }
  return mesh;
}

}  // namespace

Mesh read_mesh(const std::string& path) {
  std::string ext = lower_extension(path);
  if (ext != ".obj" && ext != ".ply")
    throw std::runtime_error("cannot read '" + path + "': unknown mesh format (expected .obj or .ply)");
  std::string data = read_file(path);
  return ext == ".obj" ? parse_obj(data, path) : parse_ply(data, path);
}

Points read_obj_positions(const std::string& path) {
  std::string text = read_file(path);
  std::vector<Eigen::Vector3d> v;
  long line_no = 0;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    ++line_no;
    LineReader r{std::string_view(text).substr(begin, end - begin)};
    begin = end + 1;
    if (r.token() != "v") continue;
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k)
      if (!parse_double(r.token(), p[k])) obj_error(path, line_no, "malformed vertex position");
    if (!p.allFinite()) obj_error(path, line_no, "vertex with a NaN or infinite coordinate");
    v.push_back(p);
  }
  if (v.empty()) throw std::runtime_error(path + ": no vertices");
  Points out(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  return out;
}

void write_mesh(const Mesh& mesh, const std::string& path) {
  std::string ext = lower_extension(path);
  if (ext != ".obj" && ext != ".ply")
    throw std::runtime_error("cannot write '" + path + "': unknown mesh format (expected .obj or .ply)");
  std::ofstream out(path, std::ios::binary);
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
  if (ext == ".obj") {
    out << "# written by toonface\n";
    char buf[128];
    for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v) {
      int n = std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", mesh.positions(v, 0), mesh.positions(v, 1),
                            mesh.positions(v, 2));
      out.write(buf, n);
    }
    for (Eigen::Index v = 0; v < mesh.uvs.rows(); ++v) {
      int n = std::snprintf(buf, sizeof buf, "vt %.9g %.9g\n", mesh.uvs(v, 0), mesh.uvs(v, 1));
      out.write(buf, n);
    }
    for (Eigen::Index t = 0; t < mesh.triangles.rows(); ++t) {
      int a = mesh.triangles(t, 0) + 1, b = mesh.triangles(t, 1) + 1, c = mesh.triangles(t, 2) + 1;
      int n = mesh.has_uvs() ? std::snprintf(buf, sizeof buf, "f %d/%d %d/%d %d/%d\n", a, a, b, b, c, c)
                             : std::snprintf(buf, sizeof buf, "f %d %d %d\n", a, b, c);
      out.write(buf, n);
    }
  } else {
    out << "ply\nformat binary_little_endian 1.0\ncomment written by toonface\n"
        << "element vertex " << mesh.positions.rows()
        << "\nproperty float x\nproperty float y\nproperty float z\n";
    if (mesh.has_uvs()) out << "property float u\nproperty float v\n";
    out << "element face " << mesh.triangles.rows()
        << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (Eigen::Index v = 0; v < mesh.positions.rows(); ++v) {
      float p[5] = {static_cast<float>(mesh.positions(v, 0)), static_cast<float>(mesh.positions(v, 1)),
                    static_cast<float>(mesh.positions(v, 2)), 0, 0};
      if (mesh.has_uvs()) {
        p[3] = static_cast<float>(mesh.uvs(v, 0));
        p[4] = static_cast<float>(mesh.uvs(v, 1));
      }
      out.write(reinterpret_cast<const char*>(p), mesh.has_uvs() ? 20 : 12);
    }
    for (Eigen::Index t = 0; t < mesh.triangles.rows(); ++t) {
      unsigned char three = 3;
      std::int32_t idx[3] = {mesh.triangles(t, 0), mesh.triangles(t, 1), mesh.triangles(t, 2)};
      out.write(reinterpret_cast<const char*>(&three), 1);
      out.write(reinterpret_cast<const char*>(idx), 12);
    }
  }
  out.close();
  if (!out) throw std::runtime_error("failed writing '" + path + "' (disk full?)");
}

std::vector<int> read_landmarks(const std::string& path) {
  std::string text = read_file(path);
  std::vector<int> out;
  std::istringstream in(text);
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    LineReader r{line};
    std::string_view first = r.token();
    if (first.empty() || first[0] == '#') continue;
    std::string_view second = r.token();
    long value = 0;
    if (!parse_int(second.empty() ? first : second, value) || !r.at_end() || value < 0 || value > INT32_MAX)
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected a vertex index, got '" +
                               line + "'");
    if (!second.empty()) {
      long k;
      if (!parse_int(first, k))
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": malformed line '" + line + "'");
    }
    out.push_back(static_cast<int>(value));
  }
  if (out.empty()) throw std::runtime_error(path + ": no landmarks");
  return out;
}

void write_landmarks(const std::vector<int>& landmarks, const std::string& path, const std::string& comment) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
  if (!comment.empty()) {
    std::istringstream lines(comment);
    std::string line;
    while (std::getline(lines, line)) out << "# " << line << "\n";
  }
  for (int v : landmarks) out << v << "\n";
  if (!out) throw std::runtime_error("failed writing '" + path + "'");
}

void check_landmarks(const std::vector<int>& landmarks, int vertex_count, const std::string& what) {
  std::vector<char> seen(static_cast<size_t>(std::max(vertex_count, 0)), 0);
  for (size_t k = 0; k < landmarks.size(); ++k) {
    int v = landmarks[k];
    if (v < 0 || v >= vertex_count)
      throw std::invalid_argument(what + ": landmark " + std::to_string(k) + " is vertex " +
                                  std::to_string(v) + ", out of range [0, " + std::to_string(vertex_count) +
                                  ")");
    if (seen[v])
      throw std::invalid_argument(what + ": landmark " + std::to_string(k) + " repeats vertex " +
                                  std::to_string(v));
    seen[v] = 1;
  }
}

}  // namespace toonface
