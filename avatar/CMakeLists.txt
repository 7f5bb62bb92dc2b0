toonface_library(toonface_avatar avatar)
target_link_libraries(toonface_avatar PUBLIC Eigen3::Eigen PRIVATE OpenMeshCore Threads::Threads)
target_include_directories(toonface_avatar SYSTEM PRIVATE /usr/include/stb)
