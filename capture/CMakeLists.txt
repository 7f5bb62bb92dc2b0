toonface_library(toonface_capture capture)
target_link_libraries(toonface_capture PUBLIC opencv_core Threads::Threads
                      PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio PkgConfig::LIBV4L2)
