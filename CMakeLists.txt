cmake_minimum_required(VERSION 3.25)
project(toonface VERSION 0.1 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TOONFACE_SANITIZE "Build with a sanitizer: address (ASan+UBSan) or thread" "")
if(TOONFACE_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(TOONFACE_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# Warnings for our own code only (third-party headers are included as SYSTEM).
set(TOONFACE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio objdetect calib3d)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glfw3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBV4L2 REQUIRED IMPORTED_TARGET libv4l2)
find_package(dlib REQUIRED)

# toonface_library(NAME FOLDER): a static library from FOLDER/src/*.cpp with public headers in
# FOLDER/include/FOLDER/*.h. A folder's include/ is its public door; src/ stays private.
function(toonface_library name folder)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                     PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE ${TOONFACE_WARNINGS})
endfunction()

add_subdirectory(avatar)
add_subdirectory(capture)
add_subdirectory(tracking)
add_subdirectory(render)
add_subdirectory(tools)

enable_testing()
add_subdirectory(tests)
add_subdirectory(tests/fuzz)  # fuzz targets (TOONFACE_FUZZ=ON, clang) and their corpus as regression tests
