find_package(benchmark REQUIRED)

# Google Benchmark programs; built with the tests, run by hand (docs/benchmarks.md).
file(GLOB bench_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(file ${bench_files})
  get_filename_component(name ${file} NAME_WE)
  add_executable(${name} ${file})
  target_link_libraries(${name} PRIVATE sel_app embree TBB::tbb benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE SELECTIVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endforeach()
