find_package(benchmark REQUIRED)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bm_*.cpp)
if(sources)
  add_executable(vibrodem_bench ${sources})
  target_link_libraries(vibrodem_bench PRIVATE vibrodem::driver vibrodem_flags benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(vibrodem_bench PRIVATE VIBRODEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(VIBRODEM_BUILD_TESTS)
    # Smoke run: the smallest headline row (warm-up of 200 disks over 1.5 periods, then 1/8 period).
    add_test(NAME bench.smoke COMMAND vibrodem_bench --benchmark_min_time=0.01
             "--benchmark_filter=^BM_StepPhases/N:200/threads:1/init:0/")
    set_tests_properties(bench.smoke PROPERTIES LABELS "bench" TIMEOUT 300
                         ENVIRONMENT "VIBRODEM_BENCH_CACHE=off")
  endif()
endif()

# Work-precision report of the integrators (tools/accuracy.sh, docs/accuracy.md).
add_executable(vibrodem_accuracy ${CMAKE_CURRENT_SOURCE_DIR}/accuracy.cpp)
target_link_libraries(vibrodem_accuracy PRIVATE vibrodem::core vibrodem_flags)
