find_package(GTest REQUIRED)
include(GoogleTest)

# Test files are named after the library they exercise, so each binary links only what it needs
# (OpenImageIO alone adds ~0.5 s of start-up to a binary):
#   core_*_test.cpp -> sel_core, io_*_test.cpp -> sel_core_io,
#   tracer_*_test.cpp -> sel_tracer, snapshot_*_test.cpp -> sel_snapshot,
#   saliency_*_test.cpp -> sel_saliency,
#   cross_*_test.cpp -> sel_snapshot and sel_tracer (one module checked against the other),
#   app_*_test.cpp -> sel_app (and may run the selective binary).
function(selective_tests prefix lib)
  file(GLOB files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${prefix}_*_test.cpp)
  foreach(file ${files})
    get_filename_component(name ${file} NAME_WE)
    add_executable(${name} ${file})
    target_link_libraries(${name} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE
      SELECTIVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      SELECTIVE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
      SELECTIVE_EXE="$<TARGET_FILE:selective>")
    gtest_discover_tests(${name} TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endforeach()
endfunction()

selective_tests(core sel_core)
selective_tests(io sel_core_io)
selective_tests(tracer sel_tracer)
selective_tests(snapshot sel_snapshot)
selective_tests(saliency sel_saliency)
selective_tests(cross "sel_snapshot;sel_tracer")
selective_tests(app sel_app)

# app tests run the binary.
file(GLOB app_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app_*_test.cpp)
foreach(file ${app_tests})
  get_filename_component(name ${file} NAME_WE)
  add_dependencies(${name} selective)
endforeach()

# The experiment page in Debian's chromium (tests/page; .ci/install-deps.sh installs chromium,
# Node and playwright-core).
add_test(NAME experiment_page_test.Browser.RunsTheProtocolAndAnalyzeReadsTheAnswers
         COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/page/experiment_test.mjs $<TARGET_FILE:selective>
                 ${PROJECT_SOURCE_DIR}/scenes)
set_tests_properties(experiment_page_test.Browser.RunsTheProtocolAndAnalyzeReadsTheAnswers
                     PROPERTIES TIMEOUT 120)

if(SELECTIVE_BENCHMARKS)
  add_subdirectory(bench)
endif()
