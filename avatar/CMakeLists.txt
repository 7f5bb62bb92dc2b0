toonface_library(toonface_avatar avatar)
pkg_check_modules(LIBWEBP REQUIRED IMPORTED_TARGET libwebp)  # EXT_texture_webp textures
# EXT_meshopt_compression: Debian's libmeshoptimizer-dev ships a CMake config (meshoptimizer::meshoptimizer);
# GLOBAL for the tests and the fuzz seeds, which encode with it.
find_package(meshoptimizer CONFIG REQUIRED GLOBAL)
target_link_libraries(toonface_avatar PUBLIC Eigen3::Eigen PRIVATE OpenMeshCore Threads::Threads PkgConfig::LIBWEBP
                      meshoptimizer::meshoptimizer)
target_include_directories(toonface_avatar SYSTEM PRIVATE /usr/include/stb)
