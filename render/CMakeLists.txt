toonface_library(toonface_render render)
target_link_libraries(toonface_render PUBLIC toonface_avatar opencv_core
                      PRIVATE opencv_imgproc opencv_videoio OpenGL::EGL OpenGL::OpenGL glfw)
