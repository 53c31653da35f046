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

# ivory_solve's report.html in headless Chromium (scripts/install-deps.sh installs it): every
# image decodes, one row per free parameter, a screenshot beside this folder's binaries.
add_test(NAME solve_report_renders_in_a_browser
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.sh ${PROJECT_BINARY_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/report_screenshot.png)
set_tests_properties(solve_report_renders_in_a_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# mpirun -np N ivory_solve against one process, bit for bit (tests/mpi_solve_test.sh: each mode
# a test; skipped without mpirun). Only in a build with MPI (IVORY_MPI).
if(IVORY_MPI)
  foreach(_mode gauss_newton adam paths analyses outputs resume kill stop chunks bad_input)
    add_test(NAME mpi_solve_${_mode}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_solve_test.sh ${PROJECT_BINARY_DIR} ${_mode})
    set_tests_properties(mpi_solve_${_mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  endforeach()
endif()
