add_executable(bench_simulate bench_simulate.cpp)
target_link_libraries(bench_simulate PRIVATE jumpsim_core benchmark::benchmark)
target_compile_definitions(bench_simulate PRIVATE JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
