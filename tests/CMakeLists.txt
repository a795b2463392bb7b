# One GoogleTest executable per tests/test_*.cpp, all against the serial base builder, and the
# builders beyond the paper's in tests/future/ against their own variants (the Python suites,
# tests/test_*.py, run under pytest: `make test`).
# SBVH_SHARED_SCENES points at ../shared/scenes; tests that need it skip when it is absent.
include(GoogleTest)
get_filename_component(SBVH_SHARED_SCENES_DEFAULT "${CMAKE_SOURCE_DIR}/../shared/scenes" ABSOLUTE)
set(SBVH_SHARED_SCENES "${SBVH_SHARED_SCENES_DEFAULT}" CACHE PATH "Real scenes folder (optional)")

# The suites of the serial base (tests/test_*.cpp) are compiled once per build that wants them:
# `make test` runs them optimized with gcc and sanitized with clang (build/asan), and leaves
# them out of the optimized clang build (SBVH_SERIAL_TESTS=OFF), which keeps the suites of the
# builders beyond the paper, on libomp.
option(SBVH_SERIAL_TESTS "Build the serial base's test suites (tests/test_*.cpp)" ON)
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
list(FILTER TEST_SOURCES EXCLUDE REGEX "/test_embree\\.cpp$")  # below, where Embree is
if(NOT SBVH_SERIAL_TESTS)
  set(TEST_SOURCES "")
endif()
foreach(source IN LISTS TEST_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE sbvh_identity_NoOpenMP sbvh_app sbvh_builder_NoOpenMP_checked sbvh_model
                        GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SBVH_DCHECKS
    SBVH_SHARED_SCENES="${SBVH_SHARED_SCENES}"
    SBVH_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    SBVH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The builders beyond the paper: tests/future/test_future_builders.cpp, compiled once, linked
# once per future variant (each executable tests the builder it links); the chunked searches
# against the one-chunk search, with FutureParallelTop's patched headers.
set(future_variants "")
foreach(entry IN LISTS SBVH_VARIANT_TABLE)
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 variant)
  list(GET fields 1 src)
  list(GET fields 3 group)
  if(group STREQUAL "future")
    list(APPEND future_variants ${variant})
    set(future_source_${variant} ${src})
  endif()
endforeach()
if(future_variants)
  add_library(test_future_builders_obj OBJECT future/test_future_builders.cpp)
  target_compile_definitions(test_future_builders_obj PRIVATE SBVH_DCHECKS)
  target_link_libraries(test_future_builders_obj PRIVATE sbvh_core sbvh_scene GTest::gtest)
  target_include_directories(test_future_builders_obj PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  foreach(variant IN LISTS future_variants)
    add_executable(test_future_${variant} $<TARGET_OBJECTS:test_future_builders_obj>)
    target_link_libraries(test_future_${variant} PRIVATE sbvh_builder_${variant}_checked sbvh_scene sbvh_core
                          GTest::gtest_main)
    gtest_discover_tests(test_future_${variant} TEST_PREFIX "${variant}." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endforeach()
endif()
if(future_source_FutureParallelTop)
  add_executable(test_chunked_search future/test_chunked_search.cpp)
  target_include_directories(test_chunked_search BEFORE PRIVATE ${future_source_FutureParallelTop}/..)
  target_compile_definitions(test_chunked_search PRIVATE SBVH_DCHECKS)
  target_link_libraries(test_chunked_search PRIVATE sbvh_builder_FutureParallelTop_checked sbvh_core GTest::gtest_main)
  gtest_discover_tests(test_chunked_search DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

# The Embree driver's pieces (tools/embree), where it is built.
if(TARGET sbvh_embree AND SBVH_SERIAL_TESTS)
  add_executable(test_embree test_embree.cpp)
  target_link_libraries(test_embree PRIVATE sbvh_embree sbvh_identity_NoOpenMP sbvh_app sbvh_builder_NoOpenMP_checked
                        GTest::gtest_main)
  gtest_discover_tests(test_embree DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

# The task-trace tool's probe: a small OpenMP program of known task structure (clang builds).
if(SBVH_HAVE_OMP_TOOLS AND NOT SBVH_SANITIZE_THREAD)
  add_executable(trace_probe trace_probe.cpp)
  target_link_libraries(trace_probe PRIVATE OpenMP::OpenMP_CXX)
endif()
