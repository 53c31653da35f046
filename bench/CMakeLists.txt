# Google Benchmark programs: every bench/*_bench.cc.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(_b ${_benches})
  get_filename_component(_bn ${_b} NAME_WE)
  add_executable(${_bn} ${_b})
  target_link_libraries(${_bn} PRIVATE ivory_solver ivory_render ivory_data ivory_model benchmark::benchmark)
endforeach()

# The recovery study (issue 6); its --quick mode is the test that keeps it from rotting.
add_executable(recovery_study recovery_study.cc)
target_link_libraries(recovery_study PRIVATE ivory_solver ivory_render ivory_data ivory_model gflags glog::glog)
add_test(NAME recovery_study_quick
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/recovery_study_test.sh $<TARGET_FILE:recovery_study>)
set_tests_properties(recovery_study_quick PROPERTIES TIMEOUT 600)
