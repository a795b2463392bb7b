# One GoogleTest executable per tests/test_*.cpp, all against the serial base builder (the
# Python suites, tests/test_*.py, run under pytest: `make test`).
# SBVH_SHARED_SCENES points at ../shared/scenes; tests that need it skip when it is absent.
include(GoogleTest)
get_filename_component(SBVH_SHARED_SCENES_DEFAULT "${CMAKE_SOURCE_DIR}/../shared/scenes" ABSOLUTE)
set(SBVH_SHARED_SCENES "${SBVH_SHARED_SCENES_DEFAULT}" CACHE PATH "Real scenes folder (optional)")

file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
list(FILTER TEST_SOURCES EXCLUDE REGEX "/test_embree\\.cpp$")  # below, where Embree is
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

# The Embree driver's pieces (tools/embree), where it is built.
if(TARGET sbvh_embree)
  add_executable(test_embree test_embree.cpp)
  target_link_libraries(test_embree PRIVATE sbvh_embree sbvh_identity_NoOpenMP sbvh_app sbvh_builder_NoOpenMP
                        GTest::gtest_main)
  gtest_discover_tests(test_embree DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

# The task-trace tool's probe: a small OpenMP program of known task structure (clang builds).
if(SBVH_HAVE_OMP_TOOLS AND NOT SBVH_SANITIZE_THREAD)
  add_executable(trace_probe trace_probe.cpp)
  target_link_libraries(trace_probe PRIVATE OpenMP::OpenMP_CXX)
endif()
