# sbvh-embree: Embree's rtcBuildBVH and CPU ambient occlusion beside the project's builder and
# renderer (README "The Embree row"). The Embree pieces are a library for the command and its
# test (tests/test_embree.cpp); the base builder's triangle clipping (base/sbvh/reference.cpp,
# which no variant changes) is compiled into it for Embree's spatial-split callback. The
# command links what the sbvh command links, but no builder variant.
add_library(sbvh_embree STATIC device.cpp bvh.cpp ao.cpp ${CMAKE_SOURCE_DIR}/base/sbvh/reference.cpp)
target_include_directories(sbvh_embree PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(sbvh_embree PUBLIC sbvh_render sbvh_core ${SBVH_EMBREE_TARGET} nlohmann_json::nlohmann_json
                      PRIVATE sbvh_util Threads::Threads)

add_executable(sbvh-embree main.cpp cmd_build.cpp cmd_ao.cpp)
# Its command-line files compiled as one unity file, as sbvh_app's (base/CMakeLists.txt): the
# timed code, rtcBuildBVH's callbacks in bvh.cpp, is in the library above.
set_target_properties(sbvh-embree PROPERTIES UNITY_BUILD ON)
target_link_libraries(sbvh-embree PRIVATE sbvh_embree sbvh_app sbvh_scene sbvh_render sbvh_core sbvh_util
                      CLI11::CLI11)
