#include "gltf_accessors.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace toonface::gltf {

namespace {

// No file may ask for more elements than a plausible avatar has (a bound on allocations).
constexpr std::size_t kMaxElements = std::size_t{1} << 26;

[[noreturn]] void fail(const std::string& what, const std::string& why) {
  throw std::runtime_error(what + ": " + why);
}

std::size_t component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

// One component at p as a double (normalized per the glTF rules when asked).
double component(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const auto v = static_cast<std::int8_t>(p[0]);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// The first byte and the stride of count elements of element_size bytes in a buffer view, checked.
struct Span {
  const unsigned char* first = nullptr;
  std::size_t stride = 0;
};

Span view_span(const tinygltf::Model& model, int view_index, std::size_t offset, std::size_t count,
               std::size_t element_size, const std::string& what) {
  if (view_index < 0 || view_index >= static_cast<int>(model.bufferViews.size()))
    fail(what, "no such buffer view");
  const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(view_index)];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) fail(what, "no such buffer");
  const std::vector<unsigned char>& data = model.buffers[static_cast<std::size_t>(view.buffer)].data;
  const std::size_t stride = view.byteStride ? view.byteStride : element_size;
  if (stride < element_size) fail(what, "byte stride smaller than an element");
  // The view itself must lie inside its buffer, and the elements inside the view.
  if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
    fail(what, "buffer view runs past the end of its buffer");
  if (count == 0) return {data.data(), stride};
  if (offset > view.byteLength) fail(what, "starts past the end of its buffer view");
  const std::size_t room = view.byteLength - offset;
  if (room < element_size || (count - 1) > (room - element_size) / stride)
    fail(what, "runs past the end of its buffer view");
  return {data.data() + view.byteOffset + offset, stride};
}

const tinygltf::Accessor& accessor(const tinygltf::Model& model, int index, const std::string& what) {
  if (index < 0 || index >= static_cast<int>(model.accessors.size())) fail(what, "no such accessor");
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(index)];
  if (a.count > kMaxElements) fail(what, "too many elements (" + std::to_string(a.count) + ")");
  if (component_size(a.componentType) == 0) fail(what, "unknown component type");
  return a;
}

}  // namespace

int component_count(const tinygltf::Accessor& a) {
  const int n = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
  return n > 0 ? n : -1;
}

Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> read_numbers(
    const tinygltf::Model& model, int index, int comps, const std::string& what) {
  const tinygltf::Accessor& a = accessor(model, index, what);
  if (component_count(a) != comps)
    fail(what,
         "has " + std::to_string(component_count(a)) + " components, expected " + std::to_string(comps));
  const std::size_t size = component_size(a.componentType);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> out =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(a.count), comps);
  if (a.bufferView >= 0) {  // no view: all zeros, then the sparse values
    const Span s = view_span(model, a.bufferView, a.byteOffset, a.count, size * std::size_t(comps), what);
    for (std::size_t r = 0; r < a.count; ++r)
      for (int c = 0; c < comps; ++c)
        out(Eigen::Index(r), c) =
            component(s.first + r * s.stride + std::size_t(c) * size, a.componentType, a.normalized);
  }
  if (a.sparse.isSparse) {
    const std::size_t n = static_cast<std::size_t>(std::max(a.sparse.count, 0));
    if (n > a.count) fail(what, "more sparse values than elements");
    const int index_type = a.sparse.indices.componentType;
    const std::size_t index_size = component_size(index_type);
    if (index_size == 0 || index_type == TINYGLTF_COMPONENT_TYPE_FLOAT) fail(what, "bad sparse index type");
    const Span is =
        view_span(model, a.sparse.indices.bufferView, std::size_t(std::max(a.sparse.indices.byteOffset, 0)),
                  n, index_size, what + " sparse indices");
    const Span vs =
        view_span(model, a.sparse.values.bufferView, std::size_t(std::max(a.sparse.values.byteOffset, 0)), n,
                  size * std::size_t(comps), what + " sparse values");
    for (std::size_t k = 0; k < n; ++k) {
      const double i = component(is.first + k * index_size, index_type, false);
      if (!(i >= 0) || i >= static_cast<double>(a.count)) fail(what, "sparse index out of range");
      for (int c = 0; c < comps; ++c)
        out(Eigen::Index(i), c) = component(vs.first + k * size * std::size_t(comps) + std::size_t(c) * size,
                                            a.componentType, a.normalized);
    }
  }
  if (!out.allFinite()) fail(what, "NaN or infinite values");
  return out;
}

std::vector<std::uint32_t> read_unsigned(const tinygltf::Model& model, int index, int comps,
                                         const std::string& what) {
  const tinygltf::Accessor& a = accessor(model, index, what);
  if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    fail(what, "not an unsigned integer accessor");
  if (a.normalized) fail(what, "normalized integers where indices are expected");
  const auto numbers = read_numbers(model, index, comps, what);
  std::vector<std::uint32_t> out(numbers.size());
  for (Eigen::Index k = 0; k < numbers.size(); ++k)
    out[std::size_t(k)] = static_cast<std::uint32_t>(numbers.data()[k]);
  return out;
}

}  // namespace toonface::gltf
