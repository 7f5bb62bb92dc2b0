# Outputs to other apps: VMC protocol (OSC over UDP), the V4L2 virtual camera, raw video.
toonface_library(toonface_outputs outputs)
target_link_libraries(toonface_outputs PUBLIC toonface_avatar toonface_capture opencv_core Eigen3::Eigen
                      PRIVATE opencv_imgproc)
