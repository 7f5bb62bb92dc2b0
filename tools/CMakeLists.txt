# Libraries that are not folders of the design card live under tools/ with the same rules
# (FOLDER/include/FOLDER/*.h public, FOLDER/src/ private): the pipeline every command shares, the outputs to
# other apps, evaluation and training (which the runtime does not link). Each folder's CMakeLists.txt defines
# toonface_FOLDER.
set(TOONFACE_TOOL_LIBRARIES)
foreach(lib outputs pipeline evaluation training)
  file(GLOB lib_srcs ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/src/*.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt AND lib_srcs)
    add_subdirectory(${lib})
    list(APPEND TOONFACE_TOOL_LIBRARIES toonface_${lib})
  endif()
endforeach()
set(TOONFACE_TOOL_LIBRARIES ${TOONFACE_TOOL_LIBRARIES} PARENT_SCOPE)

# The toonface binary: one file per subcommand in tools/toonface/, built as a library (toonface_cli)
# so that the command-line fuzzer (tests/fuzz/fuzz_cli.cpp) parses exactly the binary's arguments.
file(GLOB cmd_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/toonface/*.cpp)
list(REMOVE_ITEM cmd_srcs ${CMAKE_CURRENT_SOURCE_DIR}/toonface/main.cpp)
add_library(toonface_cli STATIC ${cmd_srcs})
target_compile_options(toonface_cli PRIVATE ${TOONFACE_WARNINGS})
target_compile_definitions(toonface_cli PRIVATE TOONFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(toonface_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/toonface)
target_link_libraries(toonface_cli PUBLIC ${TOONFACE_TOOL_LIBRARIES} toonface_avatar toonface_capture toonface_tracking toonface_render
                      CLI11::CLI11 nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc opencv_videoio)
add_executable(toonface toonface/main.cpp)
target_compile_options(toonface PRIVATE ${TOONFACE_WARNINGS})
target_link_libraries(toonface PRIVATE toonface_cli)

# Benchmarks: one executable per file in tools/bench/.
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE ${TOONFACE_TOOL_LIBRARIES} toonface_avatar toonface_capture toonface_tracking
                        toonface_render benchmark::benchmark opencv_imgcodecs opencv_videoio)
  target_include_directories(bench_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
  target_compile_definitions(bench_${name} PRIVATE TOONFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
target_link_libraries(bench_capture PRIVATE PkgConfig::TURBOJPEG opencv_imgproc)  # the flags measured raw
