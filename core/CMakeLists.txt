add_library(jumpsim_core
  load.cpp assemble.cpp constraints.cpp forces.cpp dynamics.cpp workspace.cpp events.cpp flight.cpp outputs.cpp simulate.cpp explicit_rk.cpp joint_coordinates.cpp patch.cpp trig.cpp vector_ops.cpp)
target_include_directories(jumpsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/.. ${JUMPSIM_GENERATED_DIR})
add_dependencies(jumpsim_core jumpsim_commit)  # jumpsim_commit.hpp, for everything that links core
target_link_libraries(jumpsim_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Boost::headers
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunnonlinsolfixedpoint_shared)
target_compile_definitions(jumpsim_core PUBLIC JUMPSIM_VERSION="${PROJECT_VERSION}")
