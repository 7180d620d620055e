add_executable(jumpsim main.cpp)
target_link_libraries(jumpsim PRIVATE jumpsim_sweep jumpsim_core CLI11::CLI11)
