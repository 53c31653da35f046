# Integration tests: every tests/*_test.cc links every module.
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(_t ${_tests})
  get_filename_component(_tn ${_t} NAME_WE)
  add_executable(${_tn} ${_t})
  target_link_libraries(${_tn} PRIVATE ivory_solver ivory_render ivory_data ivory_model ivory_testing
                        GTest::gtest GTest::gtest_main)
  target_compile_definitions(${_tn} PRIVATE IVORY_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${_tn} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()
