# libFuzzer harnesses (-DJUMPSIM_FUZZ=ON, clang only): every library is compiled with
# -fsanitize=fuzzer-no-link,address,undefined (top-level CMakeLists.txt), these link libFuzzer.
foreach(target fuzz_model fuzz_study)
  add_executable(${target} ${target}.cpp)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_model PRIVATE jumpsim_core)
target_link_libraries(fuzz_study PRIVATE jumpsim_optim jumpsim_sweep jumpsim_core)
target_compile_definitions(fuzz_study PRIVATE JUMPSIM_PROTOTYPE="${CMAKE_SOURCE_DIR}/configs/prototype.json")
