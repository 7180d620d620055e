# One test executable per source file under test (tests/ mirrors the sources).
include(GoogleTest)
set(JUMPSIM_TEST_DIR ${CMAKE_CURRENT_SOURCE_DIR})
file(GLOB JUMPSIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${JUMPSIM_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} support.cpp)
  target_link_libraries(${name} PRIVATE jumpsim_core GTest::gtest_main)
  if(TARGET jumpsim_sweep)
    target_link_libraries(${name} PRIVATE jumpsim_sweep)
  endif()
  if(TARGET jumpsim_optim)
    target_link_libraries(${name} PRIVATE jumpsim_optim)
  endif()
  target_compile_definitions(${name} PRIVATE
    JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" JUMPSIM_TEST_MODELS="${CMAKE_CURRENT_SOURCE_DIR}/models"
    JUMPSIM_CLI="$<TARGET_FILE:jumpsim>")
  if(JUMPSIM_SANITIZE)
    target_compile_definitions(${name} PRIVATE JUMPSIM_SANITIZED)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()

# Smoke test of the plotting scripts (scripts/plot_*.py), only where Debian's /usr/bin/python3
# can import matplotlib (python3-matplotlib).
if(EXISTS /usr/bin/python3)
  execute_process(COMMAND /usr/bin/python3 -c "import matplotlib, numpy"
                  RESULT_VARIABLE JUMPSIM_PY_MATPLOTLIB OUTPUT_QUIET ERROR_QUIET)
  if(JUMPSIM_PY_MATPLOTLIB EQUAL 0)
    add_test(NAME plots COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_plots.py)
    set_tests_properties(plots PROPERTIES TIMEOUT 600 ENVIRONMENT "MPLBACKEND=Agg;JUMPSIM=$<TARGET_FILE:jumpsim>")
  else()
    message(STATUS "plots test skipped: /usr/bin/python3 cannot import matplotlib (install python3-matplotlib)")
  endif()
endif()

# The README's and docs/'s examples and links (tests/test_docs.py): standard library only.
if(EXISTS /usr/bin/python3)
  # cmake --install into a scratch prefix, then the installed tools from PATH (tests/test_install.py).
  if(JUMPSIM_PY_MATPLOTLIB EQUAL 0)
    add_test(NAME install COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_install.py ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR})
    set_tests_properties(install PROPERTIES TIMEOUT 600)
  endif()
  add_test(NAME docs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_docs.py $<TARGET_FILE:jumpsim>)
  set_tests_properties(docs PROPERTIES TIMEOUT 300)
  # The JSON Schemas against every config and example, with Debian's python3-jsonschema.
  execute_process(COMMAND /usr/bin/python3 -c "import jsonschema"
                  RESULT_VARIABLE JUMPSIM_PY_JSONSCHEMA OUTPUT_QUIET ERROR_QUIET)
  if(JUMPSIM_PY_JSONSCHEMA EQUAL 0)
    add_test(NAME schema COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_schema.py $<TARGET_FILE:jumpsim>)
    set_tests_properties(schema PROPERTIES TIMEOUT 120)
  else()
    message(STATUS "schema test skipped: /usr/bin/python3 cannot import jsonschema (install python3-jsonschema)")
  endif()
endif()
