# The starter models of `jumpsim init`, embedded from configs/examples/ at build time.
set(JUMPSIM_TEMPLATES hopper=configs/examples/hopper.json epj=configs/examples/epj_robot.json)
set(JUMPSIM_TEMPLATE_FILES ${CMAKE_SOURCE_DIR}/configs/examples/hopper.json ${CMAKE_SOURCE_DIR}/configs/examples/epj_robot.json)
add_custom_command(
  OUTPUT ${JUMPSIM_GENERATED_DIR}/jumpsim_templates.hpp
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${JUMPSIM_GENERATED_DIR}/jumpsim_templates.hpp
          "-DTEMPLATES=${JUMPSIM_TEMPLATES}" -P ${CMAKE_SOURCE_DIR}/cmake/embed_templates.cmake
  DEPENDS ${JUMPSIM_TEMPLATE_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_templates.cmake
  COMMENT "Embedding the starter models"
  VERBATIM)

add_executable(jumpsim main.cpp init.cpp pose.cpp ${JUMPSIM_GENERATED_DIR}/jumpsim_templates.hpp)
target_include_directories(jumpsim PRIVATE ${JUMPSIM_GENERATED_DIR})
target_link_libraries(jumpsim PRIVATE jumpsim_sweep jumpsim_core CLI11::CLI11)
if(TARGET jumpsim_optim)
  target_link_libraries(jumpsim PRIVATE jumpsim_optim)
  target_compile_definitions(jumpsim PRIVATE JUMPSIM_HAVE_OPTIM)
endif()

# `cmake --install BUILD [--prefix DIR]`: jumpsim and the plotting scripts in DIR/bin (the
# scripts find jumpsim beside them), the example models and studies in DIR/share/jumpsim.
install(TARGETS jumpsim RUNTIME DESTINATION bin)
install(PROGRAMS ${CMAKE_SOURCE_DIR}/scripts/plot_model.py ${CMAKE_SOURCE_DIR}/scripts/plot_trajectory.py
                 ${CMAKE_SOURCE_DIR}/scripts/plot_sweep.py
        DESTINATION bin)
install(FILES ${CMAKE_SOURCE_DIR}/scripts/jsonc.py ${CMAKE_SOURCE_DIR}/scripts/plotting_common.py
        DESTINATION bin)  # imported by the plotting scripts beside them
install(DIRECTORY ${CMAKE_SOURCE_DIR}/configs/examples DESTINATION share/jumpsim)
install(FILES ${CMAKE_SOURCE_DIR}/docs/schema/model.schema.json ${CMAKE_SOURCE_DIR}/docs/schema/study.schema.json
        DESTINATION share/jumpsim/schema)
