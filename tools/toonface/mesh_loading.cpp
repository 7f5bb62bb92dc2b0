#include "mesh_loading.h"

#include <avatar/mesh_io.h>

#include <filesystem>
#include <stdexcept>

#include "common.h"

namespace fs = std::filesystem;

namespace toonface::cli {

LoadedMesh load_mesh_argument(const std::string& arg) {
  LoadedMesh out;
  if (fs::is_directory(arg)) {
    for (const char* name : {"base.obj", "head_skin.obj"})
      if (fs::exists(fs::path(arg) / name)) out.path = (fs::path(arg) / name).string();
    if (out.path.empty())
      throw std::runtime_error("'" + arg +
                               "' is a folder without base.obj (jeeliz set) or head_skin.obj (ICT pack)");
    for (const auto& e : fs::directory_iterator(arg))
      if (e.path().filename().string().rfind("diffuse", 0) == 0) out.texture = read_image(e.path().string());
  } else {
    out.path = arg;
  }
  out.mesh = read_mesh(out.path);
  return out;
}

std::string annotations_folder() { return project_root() + "/avatar/annotations"; }

}  // namespace toonface::cli
