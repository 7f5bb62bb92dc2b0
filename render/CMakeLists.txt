toonface_library(toonface_render render)
target_link_libraries(toonface_render PUBLIC toonface_avatar opencv_core
                      PRIVATE opencv_imgproc opencv_videoio OpenGL::EGL OpenGL::OpenGL glfw)

# Dear ImGui (Debian libimgui-dev) for the live debug panel. The .so lacks the GLFW and OpenGL 3 back
# ends: compile their sources (shipped as examples) into a small library of their own. The OpenGL 3 back
# end calls the core API directly (libglvnd exports it, as render/src/gl.h does) instead of its loader.
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
set(TOONFACE_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends)
if(NOT EXISTS ${TOONFACE_IMGUI_BACKENDS}/imgui_impl_glfw.cpp)
  message(FATAL_ERROR "Dear ImGui's GLFW / OpenGL 3 back-end sources are missing from ${TOONFACE_IMGUI_BACKENDS}: "
                      "install libimgui-dev (tools/setup), and where dpkg excludes /usr/share/doc (slim images) "
                      "allow that folder and reinstall libimgui-dev")
endif()
add_library(toonface_imgui_backends STATIC ${TOONFACE_IMGUI_BACKENDS}/imgui_impl_glfw.cpp
                                           ${TOONFACE_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp)
target_include_directories(toonface_imgui_backends PUBLIC /usr/include/imgui/backends)
target_compile_definitions(toonface_imgui_backends PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM GL_GLEXT_PROTOTYPES=1)
target_compile_options(toonface_imgui_backends PRIVATE -include GL/glcorearb.h -w)
set_target_properties(toonface_imgui_backends PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(toonface_imgui_backends PUBLIC PkgConfig::IMGUI glfw OpenGL::OpenGL)
target_link_libraries(toonface_render PRIVATE toonface_imgui_backends)
