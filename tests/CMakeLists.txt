find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per label; each directory's *.cpp files are its tests.
foreach(label unit physics regression stability)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/*.cpp)
  if(sources)
    add_executable(test_${label} ${sources})
    target_link_libraries(test_${label} PRIVATE vibrodem::driver vibrodem_flags GTest::gtest_main)
    target_include_directories(test_${label} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(test_${label} PRIVATE
      VIBRODEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
      VIBRODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      VIBRODEM_BINARY="$<TARGET_FILE:vibrodem>")
    add_dependencies(test_${label} vibrodem)
    gtest_discover_tests(test_${label} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endif()
endforeach()

# Tests that drive the command line and read its files with Python (h5py).
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.sh)
foreach(script ${cli_tests})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${script} $<TARGET_FILE:vibrodem> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS "cli" TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

# ParaView reading the XDMF sidecar (docs/visualise.md): only where pvpython (or pvbatch) is
# installed; ParaView is optional and CI does not install it.
find_program(VIBRODEM_PVPYTHON NAMES pvpython pvbatch)
if(VIBRODEM_PVPYTHON)
  add_test(NAME cli.test_xdmf_paraview
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paraview/test_xdmf_paraview.sh $<TARGET_FILE:vibrodem>
                   ${PROJECT_SOURCE_DIR} ${VIBRODEM_PVPYTHON})
  set_tests_properties(cli.test_xdmf_paraview PROPERTIES LABELS "cli;paraview" TIMEOUT 600)
endif()

# Fuzz test of the input handling (issue 13): seeded mutated scenes and corrupted checkpoints
# against the binary; fails on a signal, sanitizer report, hang, exit code outside {0, 2, 3}
# or a nonsense success. CI runs it in the sanitizer build (.ci/run); VIBRODEM_FUZZ_CASES
# sets the number of scene cases (default 300, plus a quarter as many checkpoints).
if(DEFINED ENV{VIBRODEM_FUZZ_CASES})
  set(VIBRODEM_FUZZ_CASES $ENV{VIBRODEM_FUZZ_CASES})
else()
  set(VIBRODEM_FUZZ_CASES 300)
endif()
add_test(NAME fuzz.inputs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh $<TARGET_FILE:vibrodem> ${PROJECT_SOURCE_DIR}
                 --cases ${VIBRODEM_FUZZ_CASES} --seed 1 --jobs 2)
set_tests_properties(fuzz.inputs PROPERTIES LABELS "fuzz" TIMEOUT 2400)
