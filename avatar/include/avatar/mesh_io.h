#pragma once
/// \file mesh_io.h
/// \brief Reading and writing meshes (OBJ, PLY) and landmark files.

#include <avatar/mesh.h>

#include <string>
#include <vector>

namespace toonface {

/// \brief Reads an OBJ (v, vt, f; polygons fan-triangulated; negative indices allowed) or a PLY
/// (ASCII or binary little-endian; vertex x y z, optional u v / s t, face vertex_indices).
/// UVs are kept per vertex when every vertex has one consistent vt; otherwise dropped.
/// \throw std::runtime_error with the path and the reason: missing or unreadable file, out-of-range
/// index, NaN/inf coordinate, no faces, malformed line.
Mesh read_mesh(const std::string& path);

/// \brief Reads an OBJ from memory (the parser behind read_mesh; \p name appears in errors).
Mesh parse_obj(const std::string& text, const std::string& name = "<obj>");

/// \brief Reads only the vertex positions (v lines) of an OBJ, in order (for morph targets).
Points read_obj_positions(const std::string& path);

/// \brief Writes OBJ (with vt when the mesh has UVs) or PLY (binary), chosen by the extension.
/// \throw std::runtime_error if the file cannot be written.
void write_mesh(const Mesh& mesh, const std::string& path);

/// \brief Reads a landmark file: one 0-based vertex index per line (blank lines and lines starting
/// with '#' ignored; a line "k index" with two integers takes the second).
/// \throw std::runtime_error if unreadable or malformed.
std::vector<int> read_landmarks(const std::string& path);

/// \brief Writes one vertex index per line, with an optional '#' comment header.
void write_landmarks(const std::vector<int>& landmarks, const std::string& path,
                     const std::string& comment = "");

/// \brief Checks a landmark list against a mesh: indices in range and distinct.
/// \throw std::invalid_argument naming the offending index.
void check_landmarks(const std::vector<int>& landmarks, int vertex_count, const std::string& what);

}  // namespace toonface
