# jumpsim_sweep: parameter studies over the core simulator (cli -> sweep -> core).
find_package(OpenMP REQUIRED)
add_library(jumpsim_sweep
  study_reader.cpp study.cpp points.cpp outputs.cpp csv.cpp tally.cpp manifest.cpp progress.cpp interrupt.cpp engine.cpp merge.cpp evaluate.cpp files.cpp)
target_include_directories(jumpsim_sweep PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(jumpsim_sweep PUBLIC jumpsim_core PRIVATE OpenMP::OpenMP_CXX)
