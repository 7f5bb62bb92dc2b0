// libFuzzer target: glTF 2.0 / VRM avatars: read_glb (our own avatar.glb) and the user-avatar loader
// load_gltf_scene (binary or JSON glTF, VRM 0.x / 1.0 JSON) with its drive map, report and images; on what
// loads, the face mesh and a morph target written into a copy (gltf_edit.h), which must load again.
#include <avatar/avatar_format.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_edit.h>
#include <avatar/gltf_face.h>
#include <avatar/gltf_images.h>
#include <avatar/gltf_report.h>
#include <avatar/gltf_scene.h>

#include "fuzz_input.h"

#include <algorithm>
#include <cstdio>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace toonface;
  const std::string path = fuzz::write_input(data, size, "input.glb");
  fuzz::expect_clean([&] {
    BlendshapeRig rig = read_glb(path);
    validate(rig);
  });
  fuzz::expect_clean([&] {
    const GltfScene scene = load_gltf_scene(std::vector<std::uint8_t>(data, data + size), "input", "");
    (void)gltf_scene_report(scene, map_tracker_outputs(scene)).dump();
    for (const GltfImage& image : scene.images) fuzz::expect_clean([&] { (void)decode_gltf_image(image); });
    fuzz::expect_clean([&] {
      const GltfFace face = find_gltf_face(scene);
      const Points d = Points::Constant(face.rest.vertex_count(), 3, 0.001);
      const GltfEditResult out = write_gltf_targets(std::vector<std::uint8_t>(data, data + size), "input", "",
                                                    face_target_edit(scene, face, {"jawOpen"}, {d}));
      // The copy of a file that loaded loads too, with the target on the face mesh.
      GltfScene edited;
      try {
        edited = load_gltf_scene(out.bytes, "edited", "");
      } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz_glb: the edited copy does not load: %s\n", e.what());
        __builtin_trap();
      }
      const std::vector<std::string>& names = edited.meshes.at(std::size_t(face.mesh)).target_names;
      if (std::find(names.begin(), names.end(), "jawOpen") == names.end()) {
        std::fprintf(stderr, "fuzz_glb: the edited copy has no jawOpen on the face mesh\n");
        __builtin_trap();
      }
    });
  });
  return 0;
}
