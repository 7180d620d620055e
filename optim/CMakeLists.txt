# jumpsim_optim: zero crossings, design optimisation and calibration on NLopt, least-squares
# calibration on Ceres Solver (cli -> optim -> sweep -> core).
find_package(NLopt REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenMP REQUIRED)
add_library(jumpsim_optim
  nlopt_checked.cpp study.cpp roots.cpp minimize.cpp report.cpp zero_crossing.cpp design.cpp
  least_squares.cpp identifiability.cpp calibrate.cpp run.cpp)
target_include_directories(jumpsim_optim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(jumpsim_optim PUBLIC jumpsim_sweep jumpsim_core NLopt::nlopt PRIVATE Ceres::ceres OpenMP::OpenMP_CXX)
