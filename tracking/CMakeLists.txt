toonface_library(toonface_tracking tracking)
target_link_libraries(toonface_tracking PUBLIC toonface_avatar opencv_core Eigen3::Eigen
                      PRIVATE opencv_imgproc opencv_imgcodecs opencv_objdetect opencv_calib3d dlib::dlib)
