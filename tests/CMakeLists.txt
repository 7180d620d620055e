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
  target_compile_definitions(${name} PRIVATE
    JUMPSIM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" JUMPSIM_TEST_MODELS="${CMAKE_CURRENT_SOURCE_DIR}/models"
    JUMPSIM_CLI="$<TARGET_FILE:jumpsim>")
  if(JUMPSIM_SANITIZE)
    target_compile_definitions(${name} PRIVATE JUMPSIM_SANITIZED)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
