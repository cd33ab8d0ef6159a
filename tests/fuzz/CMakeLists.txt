# libFuzzer targets for the scene parser, the OBJ/MTL path and glTF/GLB files, built with clang's
# AddressSanitizer and UndefinedBehaviorSanitizer. A project of its own because the main build
# uses g++; the top-level CMakeLists builds it as an ExternalProject when clang++ is present
# (option SELECTIVE_FUZZ), and tests/fuzz/run.sh runs it (README, "Reliability").
cmake_minimum_required(VERSION 3.20)
project(selective_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang++ (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
endif()

find_package(glm REQUIRED)
# Debian's shared libtinygltf (built with g++, uninstrumented: the fuzzer covers our checks of
# what it returns, and AddressSanitizer still sees our reads of its buffers).
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
find_library(TINYGLTF_LIBRARY tinygltf REQUIRED)

get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${ROOT}/src/core/*.cpp)
# Image I/O is not on the parsing path (and needs OpenImageIO).
list(REMOVE_ITEM CORE_SOURCES ${ROOT}/src/core/image_io.cpp)

set(SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(fuzz_core STATIC ${CORE_SOURCES})
target_include_directories(fuzz_core PUBLIC ${ROOT}/src)
target_link_libraries(fuzz_core PUBLIC glm::glm ${TINYGLTF_LIBRARY})
target_include_directories(fuzz_core PRIVATE ${TINYGLTF_INCLUDE_DIR})
target_compile_options(fuzz_core PUBLIC -O1 -g ${SANITIZE} -fsanitize=fuzzer-no-link)
target_link_options(fuzz_core PUBLIC ${SANITIZE})

foreach(name fuzz_scene fuzz_obj fuzz_gltf)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE fuzz_core)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
target_compile_definitions(fuzz_scene PRIVATE SELECTIVE_FUZZ_MESH_DIR="${ROOT}/tests/data/obj")
