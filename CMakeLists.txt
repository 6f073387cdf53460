cmake_minimum_required(VERSION 3.20)
project(vibrodem VERSION 0.1.0 LANGUAGES C CXX)

option(VIBRODEM_NATIVE "Compile for the build machine's instruction set (-march=native)" ON)
option(VIBRODEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VIBRODEM_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(VIBRODEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VIBRODEM_WERROR "Treat compiler warnings as errors" OFF)
option(VIBRODEM_MPI "Build the MPI sweep: mpirun -np K vibrodem sweep (docs/long_runs.md)" OFF)
set(VIBRODEM_ARCH "" CACHE STRING
  "Instruction set to compile for, as -march=VALUE (e.g. x86-64-v3: AVX2 without AVX-512); overrides VIBRODEM_NATIVE")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Flags shared by every target of the project, carried by an interface target
# rather than global CMAKE_CXX_FLAGS.
add_library(vibrodem_flags INTERFACE)
target_compile_features(vibrodem_flags INTERFACE cxx_std_17)
# -fno-math-errno: sqrt need not set errno, so the contact loop can vectorise (values
# are unchanged: IEEE sqrt either way).
target_compile_options(vibrodem_flags INTERFACE -Wall -Wextra -Wpedantic -fno-math-errno
  $<$<BOOL:${VIBRODEM_WERROR}>:-Werror>
  $<$<CONFIG:Release>:-O3>)
if(VIBRODEM_ARCH)
  target_compile_options(vibrodem_flags INTERFACE -march=${VIBRODEM_ARCH})
elseif(VIBRODEM_NATIVE)
  target_compile_options(vibrodem_flags INTERFACE -march=native)
endif()
if(VIBRODEM_SANITIZE)
  target_compile_options(vibrodem_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(vibrodem_flags INTERFACE -fsanitize=address,undefined)
endif()

# The core: engine, scene, observers and IO; no command line, signal or process code.
file(GLOB VIBRODEM_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/engine/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/observers/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/scene/*.cpp)
add_library(vibrodem_core ${VIBRODEM_CORE_SOURCES})
add_library(vibrodem::core ALIAS vibrodem_core)
# Installed as vibrodem::core too (find_package(vibrodem)), the name used in this tree.
set_target_properties(vibrodem_core PROPERTIES EXPORT_NAME core)
target_include_directories(vibrodem_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_include_directories(vibrodem_core SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(vibrodem_core
  PUBLIC OpenMP::OpenMP_CXX Eigen3::Eigen $<BUILD_INTERFACE:vibrodem_flags>
  PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES})
target_compile_definitions(vibrodem_core PRIVATE ${HDF5_C_DEFINITIONS}
  VIBRODEM_VERSION="${PROJECT_VERSION}")
# -fno-trapping-math on the pair pass: the compiler may evaluate a comparison that the source
# guards by another (the touch law's flags), so the loop over the contacts with an onset event
# if-converts and vectorises; values are unchanged (no reassociation, no new contractions: the
# trajectories of perf_configs/n400.toml and n800_random.toml were bitwise the same with and
# without it, and the thread- and kernel-identity tests check the bits on every build).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/engine/pair_pass.cpp
  PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
# The wall step's touch-law loop needs the same (src/engine/wall_pass.cpp).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/engine/wall_pass.cpp
  PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
# Issue 13: a scene file's defaults are examples/default.toml itself, compiled in (one source of truth).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/examples/default.toml VIBRODEM_DEFAULT_SCENE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/examples/default.toml)
configure_file(cmake/default_scene.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/vibrodem/default_scene.hpp @ONLY)
target_include_directories(vibrodem_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# The driver: the run loop (progress, signals, checkpoints, summary) and sweeps (child
# processes). Used by the command line, the tests and the benchmarks; not installed.
file(GLOB VIBRODEM_DRIVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/driver/*.cpp)
add_library(vibrodem_driver STATIC ${VIBRODEM_DRIVER_SOURCES})
add_library(vibrodem::driver ALIAS vibrodem_driver)
target_link_libraries(vibrodem_driver
  PUBLIC vibrodem::core nlohmann_json::nlohmann_json
  PRIVATE tomlplusplus::tomlplusplus vibrodem_flags)
# The sweep's cost model as calibrated (tools/calibrate_cost.sh), compiled in as the fallback
# when no cost_model.json is found at run time (src/driver/cost_model.cpp).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/perf_configs/cost_model.json VIBRODEM_COST_MODEL_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/perf_configs/cost_model.json)
configure_file(cmake/cost_model_data.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/vibrodem_cost_model_data.hpp @ONLY)
target_include_directories(vibrodem_driver PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

file(GLOB VIBRODEM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.cpp)
add_executable(vibrodem ${VIBRODEM_CLI_SOURCES})
target_link_libraries(vibrodem PRIVATE vibrodem::driver CLI11::CLI11 nlohmann_json::nlohmann_json vibrodem_flags)
target_compile_definitions(vibrodem PRIVATE VIBRODEM_VERSION="${PROJECT_VERSION}")
if(VIBRODEM_MPI)
  # Only the command line talks MPI (src/cli/mpi_sweep.cpp); the core stays MPI-free.
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(vibrodem PRIVATE MPI::MPI_CXX)
  target_compile_definitions(vibrodem PRIVATE VIBRODEM_MPI=1)
endif()

if(VIBRODEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(VIBRODEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS vibrodem_core vibrodem EXPORT vibrodemTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS vibrodem_flags EXPORT vibrodemTargets)
# The core's headers; the driver's (include/vibrodem/driver/) go with the unexported driver.
install(DIRECTORY include/vibrodem DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  PATTERN driver EXCLUDE)
install(EXPORT vibrodemTargets NAMESPACE vibrodem:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vibrodem)
configure_package_config_file(cmake/vibrodemConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/vibrodemConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vibrodem)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vibrodemConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vibrodemConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/vibrodemConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vibrodem)
