cmake_minimum_required(VERSION 3.20)
project(selective VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SELECTIVE_NATIVE "Compile for the build machine's CPU (-march=native)" ON)
option(SELECTIVE_TESTS "Build the test suite" ON)
option(SELECTIVE_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SELECTIVE_FUZZ "Build the libFuzzer targets with clang++ and run them briefly in ctest" ON)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# sqrt and friends without errno checks: nothing reads errno, and the check costs a branch and
# a call per square root in the per-sample code.
add_compile_options(-fno-math-errno)
# Nothing traps on floating-point exceptions, so the compiler may compute both sides of a
# select; without this it keeps branches around divisions and the per-lane loops of the tracer
# do not vectorise.
add_compile_options(-fno-trapping-math)
if(SELECTIVE_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(glm REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenImageIO REQUIRED)
# glTF 2.0 parsing (src/core/gltf_load.cpp). Debian's libtinygltf-dev ships tiny_gltf.h and a
# shared libtinygltf with the implementation (and stb_image) compiled in, so the header is
# included without TINYGLTF_IMPLEMENTATION and the library linked.
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h)
find_library(TINYGLTF_LIBRARY tinygltf)
if(NOT TINYGLTF_INCLUDE_DIR OR NOT TINYGLTF_LIBRARY)
  message(FATAL_ERROR "tiny_gltf.h or libtinygltf not found: install Debian's libtinygltf-dev "
                      "(bash .ci/install-deps.sh does)")
endif()

# One library per part, each linked only to what it may use, so the build keeps the design's
# dependency direction: core <- eval, tracer, snapshot, saliency, denoise <- selective <- app.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp)
list(REMOVE_ITEM CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/core/image_io.cpp)
add_library(sel_core STATIC ${CORE_SOURCES})
target_include_directories(sel_core PUBLIC src)
target_link_libraries(sel_core PUBLIC glm::glm PRIVATE ${TINYGLTF_LIBRARY})
target_include_directories(sel_core PRIVATE ${TINYGLTF_INCLUDE_DIR})

add_library(sel_core_io STATIC src/core/image_io.cpp)
target_link_libraries(sel_core_io PUBLIC sel_core PRIVATE OpenImageIO::OpenImageIO)

# The selective binary loads OpenImageIO only when it first reads or writes an image: linked, it
# pulls in about 260 shared libraries (its codecs' OpenCV, FFmpeg, GDAL, OpenVDB, DCMTK...) that
# cost 0.35 s of CPU and 130 MB at every start, --version and info included (docs/benchmarks.md,
# "Start-up"). image_io.cpp goes into a module beside the binary, and the binary gets
# image_io.h's functions from src/core/image_io_lazy/loader.cpp, which opens the module at the
# first call. Tests and benchmarks keep linking sel_core_io.
add_library(selective_image_io MODULE src/core/image_io.cpp src/core/image_io_lazy/module.cpp
            src/core/colour.cpp)
target_include_directories(selective_image_io PRIVATE src)
target_link_libraries(selective_image_io PRIVATE glm::glm OpenImageIO::OpenImageIO)
# Its own definitions bind inside it, whatever the binary that loads it defines.
target_link_options(selective_image_io PRIVATE LINKER:-Bsymbolic)
set_target_properties(selective_image_io PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY
                      ${CMAKE_BINARY_DIR})
add_library(sel_core_io_loader OBJECT src/core/image_io_lazy/loader.cpp)
target_link_libraries(sel_core_io_loader PUBLIC sel_core ${CMAKE_DL_LIBS})

file(GLOB TRACER_SOURCES CONFIGURE_DEPENDS tracer/*.cpp)
add_library(sel_tracer STATIC ${TRACER_SOURCES})
target_include_directories(sel_tracer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sel_tracer PUBLIC sel_core PRIVATE embree TBB::tbb)

find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# Never OpenGL::GL next to OSMesa: libOSMesa exports the gl* entry points itself, and with libGL
# linked too the calls go to libGL, which has no context (seen on Debian 12).
file(GLOB SNAPSHOT_SOURCES CONFIGURE_DEPENDS snapshot/*.cpp)
add_library(sel_snapshot STATIC ${SNAPSHOT_SOURCES})
target_include_directories(sel_snapshot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sel_snapshot PUBLIC sel_core PRIVATE PkgConfig::OSMESA TBB::tbb)

file(GLOB SALIENCY_SOURCES CONFIGURE_DEPENDS saliency/*.cpp)
add_library(sel_saliency STATIC ${SALIENCY_SOURCES})
target_include_directories(sel_saliency PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sel_saliency PUBLIC sel_core PRIVATE TBB::tbb)
# omp simd pragmas only (vectorised max reductions): no OpenMP runtime.
target_compile_options(sel_saliency PRIVATE -fopenmp-simd)

# The denoiser: core and TBB only (no tracer, no CLI), so it can be used on any feature buffers.
file(GLOB DENOISE_SOURCES CONFIGURE_DEPENDS src/denoise/*.cpp)
add_library(sel_denoise STATIC ${DENOISE_SOURCES})
target_link_libraries(sel_denoise PUBLIC sel_core PRIVATE TBB::tbb)

# Evaluation: image error metrics and the fixation metrics (core only), for the method's noise
# estimate, the bench, compare, pairs and the fixation report.
file(GLOB EVAL_SOURCES CONFIGURE_DEPENDS src/eval/*.cpp)
add_library(sel_eval STATIC ${EVAL_SOURCES})
target_link_libraries(sel_eval PUBLIC sel_core PRIVATE TBB::tbb)

# The method: the snapshot-to-samples pipeline, the allocation and its noise estimate, the
# adaptive rounds, screen time and the denoised frame. Above the parts it wires, below the CLI.
file(GLOB SELECTIVE_SOURCES CONFIGURE_DEPENDS src/selective/*.cpp)
add_library(sel_selective STATIC ${SELECTIVE_SOURCES})
target_link_libraries(sel_selective PUBLIC sel_core sel_eval sel_tracer sel_snapshot sel_saliency
                      sel_denoise PRIVATE TBB::tbb)
target_compile_options(sel_selective PRIVATE -fopenmp-simd)

file(GLOB APP_SOURCES CONFIGURE_DEPENDS src/app/*.cpp)
list(REMOVE_ITEM APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/app/main.cpp)
add_library(sel_app STATIC ${APP_SOURCES})
target_link_libraries(sel_app PUBLIC sel_core sel_core_io sel_eval sel_selective PRIVATE embree TBB::tbb)

add_executable(selective src/app/main.cpp)
# The loader's objects come first, so image_io.h's functions are its and sel_core_io's
# image_io.o is never pulled in; --as-needed then drops OpenImageIO (and any other library the
# binary does not call) from its start-up.
target_link_libraries(selective PRIVATE sel_core_io_loader sel_app)
target_link_options(selective PRIVATE LINKER:--as-needed)
add_dependencies(selective selective_image_io)
set_target_properties(selective PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(SELECTIVE_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # The binary starts without OpenImageIO (it loads selective_image_io.so at its first image):
  # linked again, directly or through another library, it would cost every start 0.35 s.
  add_test(NAME startup.Binary.LoadsNoOpenImageIOAtStart
           COMMAND sh -c "! ldd $<TARGET_FILE:selective> | grep OpenImageIO")
endif()

# The fuzz targets need clang (libFuzzer, AddressSanitizer, UBSan) while the rest is built with
# the default compiler, so tests/fuzz is a project of its own, configured and built here.
if(SELECTIVE_TESTS AND SELECTIVE_FUZZ)
  find_program(SELECTIVE_CLANGXX NAMES clang++ clang++-14)
  if(NOT SELECTIVE_CLANGXX)
    message(FATAL_ERROR "SELECTIVE_FUZZ needs clang++ and libFuzzer (Debian: clang "
                        "libclang-rt-14-dev; bash .ci/install-deps.sh installs them), or "
                        "configure with -DSELECTIVE_FUZZ=OFF")
  endif()
  include(ExternalProject)
  ExternalProject_Add(fuzz_targets
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz
    BINARY_DIR ${CMAKE_BINARY_DIR}/fuzz
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${SELECTIVE_CLANGXX} -DCMAKE_BUILD_TYPE=RelWithDebInfo
    BUILD_ALWAYS ON
    INSTALL_COMMAND "")
  foreach(target fuzz_scene fuzz_obj fuzz_gltf)
    string(REPLACE "fuzz_" "" short ${target})
    add_test(NAME fuzz.${short}.RunsCleanFor30Seconds
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/run.sh ${CMAKE_BINARY_DIR}/fuzz
                     ${target} 30)
    set_tests_properties(fuzz.${short}.RunsCleanFor30Seconds PROPERTIES TIMEOUT 300)
  endforeach()
endif()
