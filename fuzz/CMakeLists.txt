# The fuzz targets (libFuzzer, clang's own): each fuzz_<name>.cpp is one executable that
# `make fuzz` runs for FUZZ_SECONDS on its corpus (fuzz/corpus/<name>) and `make test` for a
# few seconds, after replaying every regression input (fuzz/regressions/<name>).
# SBVH_FUZZ compiles the whole tree with libFuzzer's coverage counters; only these link its
# main(). They test the serial base builder, compiled with the internal checks.
foreach(name scene_loader builder framing)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE sbvh_scene sbvh_render sbvh_builder_NoOpenMP_checked sbvh_core)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
