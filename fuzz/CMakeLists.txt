# libFuzzer targets (scripts/fuzz.sh builds them with clang in their own build folder, with the
# whole project compiled -fsanitize=fuzzer-no-link,address,undefined).
foreach(_f scene_fuzzer mesh_fuzzer solver_files_fuzzer)
  add_executable(${_f} ${_f}.cc)
  target_link_options(${_f} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(scene_fuzzer PRIVATE ivory_data ivory_model)
target_link_libraries(mesh_fuzzer PRIVATE ivory_data ivory_model)
target_link_libraries(solver_files_fuzzer PRIVATE ivory_solver ivory_render ivory_data ivory_model)
