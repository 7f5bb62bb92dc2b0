# GLOBAL: capture is a static library, so its users (tests, tools) link these targets too.
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET GLOBAL libturbojpeg)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET GLOBAL libavformat libavcodec libavutil)
toonface_library(toonface_capture capture)
target_link_libraries(toonface_capture PUBLIC opencv_core Threads::Threads
                      PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio PkgConfig::LIBV4L2
                              PkgConfig::TURBOJPEG PkgConfig::LIBAV)
