toonface_library(toonface_avatar avatar)
pkg_check_modules(LIBWEBP REQUIRED IMPORTED_TARGET libwebp)  # EXT_texture_webp textures
target_link_libraries(toonface_avatar PUBLIC Eigen3::Eigen PRIVATE OpenMeshCore Threads::Threads PkgConfig::LIBWEBP)
target_include_directories(toonface_avatar SYSTEM PRIVATE /usr/include/stb)
