#pragma once
// Loading a mesh argument of a command: an OBJ/PLY file, a folder holding a jeeliz-style set
// (base.obj) or the ICT-FaceKit pack (head_skin.obj), or a built-in head (`builtin-human`,
// `builtin-cartoon`, with their 68 landmarks in mesh.features), so commands run without ../shared.
#include <avatar/mesh.h>
#include <avatar/rig.h>

#include <string>

namespace toonface::cli {

/// A mesh given on the command line and where its file is.
struct LoadedMesh {
  Mesh mesh;
  std::string path;  ///< the mesh file actually read
  Image texture;     ///< the set's diffuse texture, if any
};

/// \throw std::runtime_error if \p arg is neither a readable mesh nor a folder with one.
LoadedMesh load_mesh_argument(const std::string& arg);

/// The folder of the project's own landmark annotations.
std::string annotations_folder();

}  // namespace toonface::cli
