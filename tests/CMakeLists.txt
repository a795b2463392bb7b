# One GoogleTest executable per tests/test_*.cpp, all against the serial base builder (the
# Python suites, tests/test_*.py, run under pytest: `make test`).
# SBVH_SHARED_SCENES points at ../shared/scenes; tests that need it skip when it is absent.
include(GoogleTest)
get_filename_component(SBVH_SHARED_SCENES_DEFAULT "${CMAKE_SOURCE_DIR}/../shared/scenes" ABSOLUTE)
set(SBVH_SHARED_SCENES "${SBVH_SHARED_SCENES_DEFAULT}" CACHE PATH "Real scenes folder (optional)")

file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source IN LISTS TEST_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE sbvh_identity_NoOpenMP sbvh_app sbvh_builder_NoOpenMP sbvh_model GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SBVH_SHARED_SCENES="${SBVH_SHARED_SCENES}"
    SBVH_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    SBVH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The task-trace tool's probe: a small OpenMP program of known task structure (clang builds).
if(SBVH_HAVE_OMP_TOOLS AND NOT SBVH_SANITIZE_THREAD)
  add_executable(trace_probe trace_probe.cpp)
  target_link_libraries(trace_probe PRIVATE OpenMP::OpenMP_CXX)
endif()
