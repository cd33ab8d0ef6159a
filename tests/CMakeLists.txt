find_package(GTest REQUIRED)
include(GoogleTest)

# Test files are named after the library they exercise, so each binary links only what it needs
# (OpenImageIO alone adds ~0.5 s of start-up to a binary):
#   core_*_test.cpp -> sel_core, io_*_test.cpp -> sel_core_io,
#   tracer_*_test.cpp -> sel_tracer, snapshot_*_test.cpp -> sel_snapshot,
#   saliency_*_test.cpp -> sel_saliency,
#   cross_*_test.cpp -> sel_snapshot, sel_tracer and sel_core_io (one module checked against the
#   other, on scenes that may have textures),
#   denoise_*_test.cpp -> sel_denoise and sel_tracer (the denoiser on the tracer's features),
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
selective_tests(eval sel_eval)
selective_tests(tracer sel_tracer)
selective_tests(snapshot sel_snapshot)
selective_tests(saliency "sel_saliency;sel_selective")
selective_tests(selective sel_selective)
selective_tests(cross "sel_snapshot;sel_tracer;sel_core_io;sel_eval")
selective_tests(denoise "sel_denoise;sel_tracer;sel_eval")
selective_tests(app sel_app)

# app tests run the binary.
file(GLOB app_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app_*_test.cpp)
foreach(file ${app_tests})
  get_filename_component(name ${file} NAME_WE)
  add_dependencies(${name} selective)
endforeach()

# selective farm on a one-node Slurm cluster on loopback (tests/slurm/cluster.sh). The fixture
# starts munged, slurmctld and slurmd before the tests and stops them by pid after, whatever the
# tests did; where Slurm cannot run (not root, packages missing) the start writes the reason and
# every test reports SKIPPED with it; a daemon that fails as root with the packages fails the
# start, and so the tests. RESOURCE_LOCK: the tests share the node's two CPUs.
set(SELECTIVE_SLURM_DIR ${CMAKE_CURRENT_BINARY_DIR}/slurm-cluster)
add_executable(farm_cluster_test slurm/farm_cluster_test.cpp)
target_link_libraries(farm_cluster_test PRIVATE sel_app GTest::gtest GTest::gtest_main)
target_include_directories(farm_cluster_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(farm_cluster_test PRIVATE
  SELECTIVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SELECTIVE_SLURM_DIR="${SELECTIVE_SLURM_DIR}"
  SELECTIVE_EXE="$<TARGET_FILE:selective>")
add_dependencies(farm_cluster_test selective)
add_test(NAME farm_cluster.StartSlurm
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/cluster.sh start ${SELECTIVE_SLURM_DIR})
add_test(NAME farm_cluster.StopSlurm
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/cluster.sh stop ${SELECTIVE_SLURM_DIR})
set_tests_properties(farm_cluster.StartSlurm PROPERTIES FIXTURES_SETUP slurm_cluster
                     RESOURCE_LOCK slurm_cluster TIMEOUT 60)
set_tests_properties(farm_cluster.StopSlurm PROPERTIES FIXTURES_CLEANUP slurm_cluster
                     RESOURCE_LOCK slurm_cluster TIMEOUT 60)
gtest_discover_tests(farm_cluster_test TEST_PREFIX "farm_cluster_test." DISCOVERY_TIMEOUT 60
                     PROPERTIES FIXTURES_REQUIRED slurm_cluster RESOURCE_LOCK slurm_cluster
                                TIMEOUT 300)

# The experiment page in Debian's chromium (tests/page; .ci/install-deps.sh installs chromium,
# Node and playwright-core).
add_test(NAME experiment_page_test.Browser.RunsTheProtocolAndAnalyzeReadsTheAnswers
         COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/page/experiment_test.mjs $<TARGET_FILE:selective>
                 ${PROJECT_SOURCE_DIR}/scenes)
set_tests_properties(experiment_page_test.Browser.RunsTheProtocolAndAnalyzeReadsTheAnswers
                     PROPERTIES TIMEOUT 120)

# The fixation metrics against the Python reference in ../shared/tools/fixation-metrics, on the
# same OSIE maps. The script exits 77 (skipped) without numpy, scipy, cv2 or ../shared.
set(SELECTIVE_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared)
if(EXISTS /usr/bin/python3)
  add_test(NAME fixations_crosscheck.Python.AgreesWithTheReferenceScripts
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fixations_crosscheck.py
                   $<TARGET_FILE:selective> ${SELECTIVE_SHARED_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/fixations_crosscheck --stems 1351-1360)
else()
  add_test(NAME fixations_crosscheck.Python.AgreesWithTheReferenceScripts
           COMMAND sh -c "echo 'skipped: needs /usr/bin/python3 (Debian python3-numpy, python3-scipy, python3-opencv)'; exit 77")
endif()
set_tests_properties(fixations_crosscheck.Python.AgreesWithTheReferenceScripts
                     PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# No function in the product's code longer than 150 lines (tests/tools/long_functions.sh;
# skipped without Universal Ctags).
add_test(NAME house.Functions.AtMost150Lines
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/long_functions.sh 150)
set_tests_properties(house.Functions.AtMost150Lines PROPERTIES SKIP_RETURN_CODE 77)

# The includes follow the layers (core below eval, tracer, snapshot, saliency and denoise, those
# below selective, selective below app; no GL or Embree where they do not belong).
add_test(NAME house.Includes.FollowTheLayers
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/layers.sh)

# The README is at most 400 lines, no page carries issue numbers, every relative link resolves
# and no file cites a design document that is not in the repository.
add_test(NAME docs.Pages.FollowTheHouseRules
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/docs_check.sh)

# docs/commands.md is generated from the commands' option tables: it must be what
# `selective help --markdown` prints (regenerate it with that command when an option changes).
add_test(NAME docs.Commands.MatchesTheHelp
         COMMAND sh -c "$<TARGET_FILE:selective> help --markdown | \
                        diff -u ${PROJECT_SOURCE_DIR}/docs/commands.md - && echo up to date")

# The README and the docs' examples use only options their command's --help lists.
add_test(NAME docs.Examples.UseOptionsTheHelpLists
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/readme_options.sh $<TARGET_FILE:selective>)

# The bundled glTF scene is generated: the file in the repository must be what its script writes
# (pure Python, no packages), so an edit to one without the other is caught.
if(EXISTS /usr/bin/python3)
  add_test(NAME bundled_scenes.Courtyard.IsWhatItsScriptWrites
           COMMAND sh -c "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/scenes/tools/make_gltf_scene.py \
                          ${CMAKE_CURRENT_BINARY_DIR}/courtyard.glb > /dev/null && \
                          cmp ${CMAKE_CURRENT_BINARY_DIR}/courtyard.glb \
                              ${PROJECT_SOURCE_DIR}/scenes/courtyard.glb")
endif()

if(SELECTIVE_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Reliability under faults (tests/fault). temporaries_test: render --resume's clean-up keeps a
# live process's temporaries. disk_full_test: a frame written while the disk fills (an
# LD_PRELOAD shim fails each of its writes in turn) is never left broken and marked complete.
# The shim interposes glibc's calls, so it is built only on Linux with GCC.
add_executable(fault_temporaries_test fault/temporaries_test.cpp)
target_link_libraries(fault_temporaries_test PRIVATE sel_core_io GTest::gtest GTest::gtest_main)
gtest_discover_tests(fault_temporaries_test TEST_PREFIX "fault_temporaries_test."
                     DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  include(CheckLanguage)
  check_language(C)
endif()
if(CMAKE_C_COMPILER)
  enable_language(C)
  find_package(Threads REQUIRED)
  add_library(fail_writes SHARED fault/fail_writes.c)
  target_link_libraries(fail_writes PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
  add_executable(fault_disk_full_test fault/disk_full_test.cpp)
  target_link_libraries(fault_disk_full_test PRIVATE sel_core_io GTest::gtest GTest::gtest_main)
  target_compile_definitions(fault_disk_full_test PRIVATE
    SELECTIVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SELECTIVE_EXE="$<TARGET_FILE:selective>"
    FAIL_WRITES_SHIM="$<TARGET_FILE:fail_writes>")
  add_dependencies(fault_disk_full_test selective fail_writes)
  gtest_discover_tests(fault_disk_full_test TEST_PREFIX "fault_disk_full_test."
                       DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()
