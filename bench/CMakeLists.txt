add_executable(bench_simulate bench_simulate.cpp)
target_link_libraries(bench_simulate PRIVATE jumpsim_core benchmark::benchmark)
target_compile_definitions(bench_simulate PRIVATE JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

if(TARGET jumpsim_sweep)
  add_executable(bench_sweep bench_sweep.cpp)
  target_link_libraries(bench_sweep PRIVATE jumpsim_sweep jumpsim_core benchmark::benchmark)
  target_compile_definitions(bench_sweep PRIVATE JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
