cmake_minimum_required(VERSION 3.20)
project(sbvh_openmp LANGUAGES CXX)

# One build folder per compiler (build/gcc, build/clang). Inside it the builder (base/sbvh) is
# compiled once per variant, from its own patched copy; everything else once.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# Same tree from gcc and clang: no fused multiply-add contraction, no fast-math.
add_compile_options(-ffp-contract=off -Wall -Wextra)

option(SBVH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SBVH_SANITIZE_THREAD "Build with ThreadSanitizer" OFF)
# OFF is the portable flavour (README "Carrying the binaries"): no OpenImageIO, whose 250
# shared libraries could not be carried to a machine where nothing can be installed; image
# files are then an error, and renders are timed without writing one.
option(SBVH_WITH_IMAGES "Read and write image files with OpenImageIO" ON)
if(NOT SBVH_WITH_IMAGES AND SBVH_BUILD_TESTS)
  message(FATAL_ERROR "SBVH_WITH_IMAGES=OFF needs -DSBVH_BUILD_TESTS=OFF: the test suites write and read images")
endif()
if(SBVH_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread -g -O1)
  add_link_options(-fsanitize=thread)
endif()
# AddressSanitizer and UndefinedBehaviorSanitizer (clang), every report fatal: the memory
# check of `make test` (build/asan) and the fuzz targets' build. tinygltf is then compiled here
# from its header, instrumented, instead of linking Debian's libtinygltf.so, which the
# sanitizers cannot see into (base/CMakeLists.txt).
option(SBVH_SANITIZE_ADDRESS "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
if(SBVH_SANITIZE_ADDRESS)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(SBVH_SANITIZED)  # the slowest tests take fewer seeds (tests/test_stiff_random.cpp)
endif()
# The fuzz targets (fuzz/): libFuzzer's coverage counters in every object, clang only.
option(SBVH_FUZZ "Build the fuzz targets (fuzz/, clang's libFuzzer)" OFF)
if(SBVH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SBVH_FUZZ needs clang (libFuzzer); this is ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# clang's source-based line coverage (`make fuzz` reports the loader's, build/fuzz-coverage).
option(SBVH_COVERAGE "Compile with clang's source-based coverage" OFF)
if(SBVH_COVERAGE)
  add_compile_options(-fprofile-instr-generate -fcoverage-mapping)
  add_link_options(-fprofile-instr-generate)
endif()
# The internal checks of base/util/check.h (SBVH_DCHECK) in every target: the race check's
# build; the test suites link checked builders of their own (base/CMakeLists.txt).
option(SBVH_DCHECKS "Compile the internal checks (SBVH_DCHECK) into every target" OFF)
if(SBVH_DCHECKS)
  add_compile_definitions(SBVH_DCHECKS)
endif()

find_package(Python3 REQUIRED COMPONENTS Interpreter)

# The variants come from the registry, patches/series.* (scripts/sbvhlib/registry.py), which
# also prepares each one's patched copy of base/sbvh under SBVH_VARIANT_ROOT. SBVH_VARIANTS
# picks some of them (empty: all); SBVH_EXTRA_SERIES adds NAME=SERIES variants whose series
# files live elsewhere (the race check's canary).
set(SBVH_VARIANTS "" CACHE STRING "Builder variants to compile (empty: every series in patches/)")
set(SBVH_EXTRA_SERIES "" CACHE STRING "NAME=SERIES variants from series files outside patches/")
set(SBVH_VARIANT_ROOT "${CMAKE_BINARY_DIR}/variants" CACHE PATH "Where the patched copies of base/sbvh go")
execute_process(
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/scripts/variants.py cmake --out ${SBVH_VARIANT_ROOT}
          --only ${SBVH_VARIANTS} --extra ${SBVH_EXTRA_SERIES}
  OUTPUT_VARIABLE SBVH_VARIANT_TABLE OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_VARIABLE variants_error RESULT_VARIABLE variants_result)
if(NOT variants_result EQUAL 0)
  message(FATAL_ERROR "scripts/variants.py could not prepare the variants:\n${variants_error}")
endif()
# Re-run this when the builder, a series or a patch changes, so the patched copies follow.
file(GLOB variant_inputs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/base/sbvh/* ${CMAKE_SOURCE_DIR}/patches/*)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${variant_inputs})

find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenCL REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PkgConfig REQUIRED)
if(SBVH_WITH_IMAGES)
  # OpenImageIO's CMake config drags in opencv's include folder; pkg-config does not.
  pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
endif()
find_package(Threads REQUIRED)

add_compile_definitions(CL_TARGET_OPENCL_VERSION=120 GLM_FORCE_XYZW_ONLY)

add_subdirectory(base)

# The task-trace tool (omp/trace/task_trace.cpp), an OMPT library that libomp loads through
# OMP_TOOL_LIBRARIES: built where the compiler has omp-tools.h (clang; libgomp has no OMPT).
include(CheckIncludeFileCXX)
check_include_file_cxx(omp-tools.h SBVH_HAVE_OMP_TOOLS)
if(SBVH_HAVE_OMP_TOOLS AND NOT SBVH_SANITIZE_THREAD)
  add_library(sbvh_task_trace SHARED omp/trace/task_trace.cpp)
  set_target_properties(sbvh_task_trace PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/omp)
  target_link_libraries(sbvh_task_trace PRIVATE Threads::Threads)
endif()
# The Embree driver (tools/embree, README "The Embree row"): built where Embree 3 is installed
# (Debian: libembree-dev), left out otherwise; nothing else needs it. Not under ThreadSanitizer,
# since neither Embree nor its TBB threads are instrumented.
option(SBVH_WITH_EMBREE "Build tools/embree (sbvh-embree) when Embree 3 is installed" ON)
set(SBVH_EMBREE_TARGET "")
if(NOT SBVH_WITH_EMBREE)
  set(embree_status "not built (SBVH_WITH_EMBREE=OFF)")
elseif(SBVH_SANITIZE_THREAD)
  set(embree_status "not built (not with ThreadSanitizer)")
else()
  find_package(embree 3 QUIET)
  if(embree_FOUND AND TARGET embree)
    set(SBVH_EMBREE_TARGET embree)
    set(embree_status "built against Embree ${embree_VERSION} (${embree_DIR})")
  else()
    # An installation without Embree's CMake package: its header and library alone.
    find_path(SBVH_EMBREE_INCLUDE_DIR embree3/rtcore.h)
    find_library(SBVH_EMBREE_LIBRARY embree3)
    if(SBVH_EMBREE_INCLUDE_DIR AND SBVH_EMBREE_LIBRARY)
      add_library(sbvh_embree_library INTERFACE)
      target_include_directories(sbvh_embree_library INTERFACE ${SBVH_EMBREE_INCLUDE_DIR})
      target_link_libraries(sbvh_embree_library INTERFACE ${SBVH_EMBREE_LIBRARY})
      set(SBVH_EMBREE_TARGET sbvh_embree_library)
      set(embree_status "built against ${SBVH_EMBREE_LIBRARY}")
    else()
      set(embree_status "not built (Embree 3 not found: apt-get install libembree-dev)")
    endif()
  endif()
endif()
if(SBVH_EMBREE_TARGET)
  add_subdirectory(tools/embree)
endif()
message(STATUS "Embree driver (tools/embree/sbvh-embree): ${embree_status}")

# The scaling model (model/): task graphs from 1-thread traces, work/span and the scheduling
# simulator, as a library (for the tests) and the sbvh-model command. No OpenMP in it. The
# sanitized builds run the library's tests but never the command, whose main (CLI11 and JSON)
# took 33 s of clang's compile time under AddressSanitizer: they leave it out.
add_library(sbvh_model STATIC model/task_graph.cpp model/span.cpp model/simulate.cpp)
target_include_directories(sbvh_model PUBLIC ${CMAKE_SOURCE_DIR})
if(NOT (SBVH_SANITIZE_ADDRESS OR SBVH_SANITIZE_THREAD))
  add_executable(sbvh-model model/main.cpp)
  set_target_properties(sbvh-model PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/model)
  target_link_libraries(sbvh-model PRIVATE sbvh_model sbvh_util CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()

if(SBVH_FUZZ)
  add_subdirectory(fuzz)
endif()

if(SBVH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
