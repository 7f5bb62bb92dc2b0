# Fuzzing the parsers of outside input (see docs/design/reliability.md).
# - Always: fuzz_replay_NAME runs target NAME's LLVMFuzzerTestOneInput over tests/fuzz/corpus/NAME/
#   (the seeds and every crash the fuzzers found), registered with ctest as fuzz_regress_NAME.
# - TOONFACE_FUZZ=ON (clang only): fuzz_NAME, the libFuzzer executables, and coverage instrumentation
#   of the parser libraries. tools/fuzz configures, builds and runs them for a bounded time.
option(TOONFACE_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)

set(TOONFACE_FUZZ_TARGETS obj ply landmarks pts asm pca ict glb drive_map avatar_json csv cli eye eye_labels vmc jpeg)
set(TOONFACE_FUZZ_LIBS_obj toonface_avatar)
set(TOONFACE_FUZZ_LIBS_ply toonface_avatar)
set(TOONFACE_FUZZ_LIBS_landmarks toonface_avatar)
set(TOONFACE_FUZZ_LIBS_pts toonface_tracking)
set(TOONFACE_FUZZ_LIBS_asm toonface_tracking)
set(TOONFACE_FUZZ_LIBS_pca toonface_avatar)
set(TOONFACE_FUZZ_LIBS_ict toonface_avatar)
set(TOONFACE_FUZZ_LIBS_glb toonface_avatar)
set(TOONFACE_FUZZ_LIBS_drive_map toonface_avatar)
set(TOONFACE_FUZZ_LIBS_avatar_json toonface_avatar)
set(TOONFACE_FUZZ_LIBS_csv toonface_tracking)
set(TOONFACE_FUZZ_LIBS_cli toonface_cli)
set(TOONFACE_FUZZ_LIBS_eye toonface_tracking)
set(TOONFACE_FUZZ_LIBS_eye_labels toonface_tracking)
set(TOONFACE_FUZZ_LIBS_vmc toonface_outputs)
set(TOONFACE_FUZZ_LIBS_jpeg toonface_capture)

if(TOONFACE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TOONFACE_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  # Coverage feedback from the parsers themselves, not only from the harnesses.
  foreach(lib toonface_avatar toonface_tracking toonface_cli toonface_capture)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
  target_compile_options(toonface_outputs PRIVATE -fsanitize=fuzzer-no-link)  # vmc
endif()

foreach(name ${TOONFACE_FUZZ_TARGETS})
  add_executable(fuzz_replay_${name} fuzz_${name}.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_${name} PRIVATE ${TOONFACE_FUZZ_LIBS_${name}})
  add_test(NAME fuzz_regress_${name} COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(TOONFACE_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${name} PRIVATE ${TOONFACE_FUZZ_LIBS_${name}})
  endif()
endforeach()

add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE toonface_avatar toonface_tracking toonface_training opencv_imgproc
                      opencv_imgcodecs PkgConfig::TURBOJPEG
                      meshoptimizer::meshoptimizer nlohmann_json::nlohmann_json)
target_include_directories(fuzz_make_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../common)  # meshopt_glb.h
