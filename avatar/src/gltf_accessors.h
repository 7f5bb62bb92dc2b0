#pragma once
// Private to toonface_avatar: bounds-checked reading of glTF accessors from a tinygltf model (any
// component type, normalized integers as KHR_mesh_quantization allows, sparse substitution), for
// gltf_scene.cpp. Every error is a std::runtime_error "WHAT: why" (the caller adds the file's name).
#include "tiny_gltf_include.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace toonface::gltf {

/// Row-major count x comps values of accessor \p index as doubles: floats as they are, integers
/// normalized to [0, 1] / [-1, 1] when the accessor says so, else as integers.
/// \throw std::runtime_error if the accessor does not exist, has another component count, an unknown
/// component type, runs past its buffer, has non-finite values, or a sparse part out of range.
Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> read_numbers(
    const tinygltf::Model& model, int index, int comps, const std::string& what);

/// The unsigned integers of an integer accessor (indices, joints), comps per element, flattened.
/// \throw std::runtime_error as read_numbers, or for a float or signed accessor.
std::vector<std::uint32_t> read_unsigned(const tinygltf::Model& model, int index, int comps,
                                         const std::string& what);

/// The number of components of an accessor's type (1 SCALAR ... 16 MAT4), or -1.
int component_count(const tinygltf::Accessor& accessor);

}  // namespace toonface::gltf
