include(GoogleTest)
# One test executable per file: tests/FOLDER/NAME.cpp -> FOLDER_NAME, linked with that folder's
# library (tests/tools/ link them all and run the built binary). tests/common/ holds shared helpers.
set(TOONFACE_TEST_LIBS_avatar toonface_avatar)
set(TOONFACE_TEST_LIBS_capture toonface_capture)
set(TOONFACE_TEST_LIBS_tracking toonface_tracking)
set(TOONFACE_TEST_LIBS_render toonface_render)
set(TOONFACE_TEST_LIBS_tools ${TOONFACE_TOOL_LIBRARIES} toonface_avatar toonface_capture toonface_tracking
    toonface_render)
# tests/pipeline, tests/outputs, tests/evaluation, tests/training: the libraries under tools/.
foreach(lib ${TOONFACE_TOOL_LIBRARIES})
  string(REPLACE "toonface_" "" folder ${lib})
  set(TOONFACE_TEST_LIBS_${folder} ${lib})
endforeach()
foreach(folder avatar capture tracking render outputs pipeline evaluation training tools)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  foreach(src ${srcs})
    get_filename_component(name ${src} NAME_WE)
    set(target ${folder}_${name})
    add_executable(${target} ${src})
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
    target_link_libraries(${target} PRIVATE ${TOONFACE_TEST_LIBS_${folder}} GTest::gtest GTest::gtest_main
                          GTest::gmock opencv_imgcodecs opencv_imgproc opencv_videoio nlohmann_json::nlohmann_json)
    target_compile_definitions(${target} PRIVATE TOONFACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                               TOONFACE_BIN="$<TARGET_FILE:toonface>")
    if(folder STREQUAL "tools")
      add_dependencies(${target} toonface)
    endif()
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900
                         ENVIRONMENT "EGL_PLATFORM=surfaceless")
  endforeach()
endforeach()
# The EXT_meshopt_compression tests encode with libmeshoptimizer themselves (tests/common/meshopt_glb.h).
target_link_libraries(avatar_gltf_meshopt PRIVATE meshoptimizer::meshoptimizer)
target_link_libraries(avatar_gltf_edit PRIVATE meshoptimizer::meshoptimizer)
