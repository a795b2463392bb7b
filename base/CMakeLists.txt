# The libraries, bottom up; dependencies point one way: app -> locality -> render; app ->
# scene, builder -> core -> util. Only the builder (sbvh/) is compiled per variant, from the registry's patched copy.
# Every library's headers are included as "<folder>/<file>.h" from base/.
set(SBVH_BASE ${CMAKE_CURRENT_SOURCE_DIR})

# util: small helpers with one home each (atomic files, hashes, memory, timing, resource usage).
add_library(sbvh_util STATIC util/atomic_file.cpp util/hash.cpp util/memory.cpp util/resource_usage.cpp)
target_include_directories(sbvh_util PUBLIC ${SBVH_BASE})

# core: what every layer shares and no patch changes: bounds, triangle, tree, SAH, tree walk
# and hashes, ray/box and watertight ray/triangle intersection, the tree verifier, and the
# builder's interface (core/build.h).
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS core/*.cpp)
add_library(sbvh_core STATIC ${CORE_SOURCES})
target_link_libraries(sbvh_core PUBLIC sbvh_util glm::glm)

# scene: glTF loading and writing, procedural generators.
# The sanitized and fuzzing builds compile tinygltf here from its header, instrumented.
file(GLOB SCENE_SOURCES CONFIGURE_DEPENDS scene/*.cpp)
list(FILTER SCENE_SOURCES EXCLUDE REGEX ".*/tinygltf_instrumented\\.cpp$")
if(SBVH_SANITIZE_ADDRESS OR SBVH_FUZZ)
  add_library(sbvh_tinygltf STATIC scene/tinygltf_instrumented.cpp)
  target_link_libraries(sbvh_tinygltf PUBLIC nlohmann_json::nlohmann_json)
  # Images are never decoded (gltf_loader.cpp sets its own image loader): no stb_image, in
  # every file that includes tiny_gltf.h.
  target_compile_definitions(sbvh_tinygltf PUBLIC TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE)
  target_include_directories(sbvh_tinygltf INTERFACE $<TARGET_PROPERTY:TinyGLTF::TinyGLTF,INTERFACE_INCLUDE_DIRECTORIES>)
  set(tinygltf sbvh_tinygltf)
else()
  set(tinygltf TinyGLTF::TinyGLTF)
endif()
add_library(sbvh_scene STATIC ${SCENE_SOURCES})
target_link_libraries(sbvh_scene PUBLIC sbvh_core PRIVATE sbvh_util ${tinygltf} nlohmann_json::nlohmann_json)

# render: the OpenCL ambient-occlusion renderer and its CPU reference. Image files go through
# OpenImageIO in a plugin that render/image_io.cpp loads on first use (render/image_files.cpp),
# so that no binary loads OpenImageIO's ~260 libraries at start (0.22 s against 3 ms).
file(GLOB RENDER_SOURCES CONFIGURE_DEPENDS render/*.cpp)
list(FILTER RENDER_SOURCES EXCLUDE REGEX ".*/image_files\\.cpp$")
add_library(sbvh_render STATIC ${RENDER_SOURCES})
target_link_libraries(sbvh_render PUBLIC sbvh_core OpenCL::OpenCL PRIVATE sbvh_util Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(sbvh_render PRIVATE SBVH_KERNEL_DIR="${SBVH_BASE}/render/kernels"
                           SBVH_WITH_IMAGES=$<BOOL:${SBVH_WITH_IMAGES}>)
if(SBVH_WITH_IMAGES)
  add_library(sbvh_image_files MODULE render/image_files.cpp)
  target_link_libraries(sbvh_image_files PRIVATE PkgConfig::OIIO)
  set_target_properties(sbvh_image_files PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/render)
  target_compile_definitions(sbvh_render PRIVATE SBVH_IMAGE_PLUGIN="$<TARGET_FILE:sbvh_image_files>")
  add_dependencies(sbvh_render sbvh_image_files)
endif()

# locality: memory-locality measures of a tree's layout, the cache-model replay of a render's
# rays over it, and the depth-first relayout (the causal test of the paper's section 6).
file(GLOB LOCALITY_SOURCES CONFIGURE_DEPENDS locality/*.cpp)
add_library(sbvh_locality STATIC ${LOCALITY_SOURCES})
target_link_libraries(sbvh_locality PUBLIC sbvh_render sbvh_core)

# app: the sbvh command's subcommands, without main() and without the per-variant pieces.
# It calls sbvh::build (core/build.h), which the variant's builder library defines.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS app/*.cpp)
list(FILTER APP_SOURCES EXCLUDE REGEX ".*/(main|runtime_none|variant_name)\\.cpp$")
add_library(sbvh_app STATIC ${APP_SOURCES})
# Its files include CLI11 and nlohmann/json, whose parsing and inline code were most of their
# compile time (CLI11 alone, 6.9 s a file with gcc), so they are compiled as two unity files:
# the sbvh command's subcommands, which call the variant's builder, and what sbvh-embree
# shares with them (a unity object is linked whole, and sbvh-embree links no builder). It
# times nothing; the timed code, the builders, stays one unit per file.
set(APP_COMMANDS ${APP_SOURCES})
list(FILTER APP_COMMANDS INCLUDE REGEX ".*/cmd_[a-z_]+\\.cpp$")
set(APP_SHARED ${APP_SOURCES})
list(FILTER APP_SHARED EXCLUDE REGEX ".*/cmd_[a-z_]+\\.cpp$")
set_source_files_properties(${APP_COMMANDS} PROPERTIES UNITY_GROUP commands)
set_source_files_properties(${APP_SHARED} PROPERTIES UNITY_GROUP shared)
set_target_properties(sbvh_app PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
target_link_libraries(sbvh_app PUBLIC sbvh_scene sbvh_render sbvh_locality sbvh_core nlohmann_json::nlohmann_json CLI11::CLI11
                      PRIVATE sbvh_util)

# main() is the same for every variant: compiled once (CLI11 is a heavy header).
add_library(sbvh_main OBJECT app/main.cpp)
target_link_libraries(sbvh_main PUBLIC sbvh_app)

# One builder and one binary per variant. sbvh_identity_<V> says what the binary is: its
# variant's name and its parallel runtime (app/runtime_none.cpp, or omp/runtime_openmp.cpp,
# the only code that queries the OpenMP runtime).
foreach(entry IN LISTS SBVH_VARIANT_TABLE)
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 variant)
  list(GET fields 1 src)
  list(GET fields 2 runtime)
  file(GLOB builder_sources CONFIGURE_DEPENDS ${src}/*.cpp)
  add_library(sbvh_builder_${variant} STATIC ${builder_sources})
  # The variant's own folder first, so "sbvh/..." means its patched copy; core's headers
  # come from base/ through sbvh_core.
  target_include_directories(sbvh_builder_${variant} PRIVATE ${src}/..)
  target_link_libraries(sbvh_builder_${variant} PUBLIC sbvh_core)

  # Only the name is compiled per variant (a light header: this was 30% of gcc's build when
  # it included the app's); the runtime's glue is compiled once, sbvh_runtime_<runtime>.
  add_library(sbvh_identity_${variant} OBJECT app/variant_name.cpp)
  target_compile_definitions(sbvh_identity_${variant} PRIVATE SBVH_VARIANT="${variant}")
  if(NOT TARGET sbvh_runtime_${runtime})
    if(runtime STREQUAL "openmp")
      add_library(sbvh_runtime_${runtime} STATIC ${CMAKE_SOURCE_DIR}/omp/runtime_openmp.cpp)
      target_link_libraries(sbvh_runtime_${runtime} PUBLIC sbvh_app OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
    else()
      add_library(sbvh_runtime_${runtime} STATIC app/runtime_none.cpp)
      target_link_libraries(sbvh_runtime_${runtime} PUBLIC sbvh_app)
    endif()
  endif()
  target_link_libraries(sbvh_identity_${variant} PUBLIC sbvh_runtime_${runtime})
  if(runtime STREQUAL "openmp")
    target_link_libraries(sbvh_builder_${variant} PUBLIC OpenMP::OpenMP_CXX)
  endif()

  add_executable(sbvh-${variant} $<TARGET_OBJECTS:sbvh_main>)
  target_link_libraries(sbvh-${variant} PRIVATE sbvh_identity_${variant} sbvh_app sbvh_builder_${variant})

  # The C++ tests (tests/CMakeLists.txt) and the fuzz targets (fuzz/) link the builders they
  # test compiled once more with the internal checks of util/check.h, which the timed
  # binaries leave out.
  list(GET fields 3 group)
  if((SBVH_BUILD_TESTS OR SBVH_FUZZ) AND (group STREQUAL "serial" OR group STREQUAL "future"))
    add_library(sbvh_builder_${variant}_checked STATIC ${builder_sources})
    target_include_directories(sbvh_builder_${variant}_checked PRIVATE ${src}/..)
    target_compile_definitions(sbvh_builder_${variant}_checked PRIVATE SBVH_DCHECKS)
    target_link_libraries(sbvh_builder_${variant}_checked PUBLIC sbvh_core)
    if(runtime STREQUAL "openmp")
      target_link_libraries(sbvh_builder_${variant}_checked PUBLIC OpenMP::OpenMP_CXX)
    endif()
  endif()
endforeach()

# The race check's probe of the tool itself (see tests/archer_nested_probe.cpp).
if(SBVH_SANITIZE_THREAD)
  add_executable(archer_nested_probe ${CMAKE_SOURCE_DIR}/tests/archer_nested_probe.cpp)
  target_link_libraries(archer_nested_probe PRIVATE OpenMP::OpenMP_CXX)
endif()
