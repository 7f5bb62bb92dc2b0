// libFuzzer target: glTF 2.0 / VRM avatars: read_glb (our own avatar.glb) and the user-avatar loader
// load_gltf_scene (binary or JSON glTF, VRM 0.x / 1.0 JSON) with its drive map, report and images.
#include <avatar/avatar_format.h>
#include <avatar/gltf_drive.h>
#include <avatar/gltf_images.h>
#include <avatar/gltf_report.h>
#include <avatar/gltf_scene.h>

#include "fuzz_input.h"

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
  });
  return 0;
}
