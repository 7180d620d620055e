add_executable(bench_simulate bench_simulate.cpp)
target_link_libraries(bench_simulate PRIVATE jumpsim_core benchmark::benchmark)
target_compile_definitions(bench_simulate PRIVATE JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

if(TARGET jumpsim_sweep)
  add_executable(bench_sweep bench_sweep.cpp)
  target_link_libraries(bench_sweep PRIVATE jumpsim_sweep jumpsim_core benchmark::benchmark)
  target_compile_definitions(bench_sweep PRIVATE JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

if(TARGET jumpsim_optim)
  add_executable(bench_optim bench_optim.cpp)
  target_link_libraries(bench_optim PRIVATE jumpsim_optim jumpsim_sweep jumpsim_core benchmark::benchmark)
  target_compile_definitions(bench_optim PRIVATE JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

add_executable(bench_integrators bench_integrators.cpp)
target_link_libraries(bench_integrators PRIVATE jumpsim_core benchmark::benchmark SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared)
target_compile_definitions(bench_integrators PRIVATE JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
