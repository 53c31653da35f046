# Google Benchmark programs: every bench/*_bench.cc.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(_b ${_benches})
  get_filename_component(_bn ${_b} NAME_WE)
  add_executable(${_bn} ${_b})
  target_link_libraries(${_bn} PRIVATE ivory_solver ivory_render ivory_data ivory_model benchmark::benchmark)
endforeach()

# The recovery study (issue 6); its --quick mode is the test that keeps it from rotting.
# study/: its runs, evaluation and report, apart from the flags and stages of recovery_study.cc.
add_library(ivory_study STATIC study/study_runs.cc study/study_evaluation.cc study/study_report.cc)
target_link_libraries(ivory_study PUBLIC ivory_solver ivory_render ivory_data ivory_model glog::glog)
add_executable(recovery_study recovery_study.cc)
target_link_libraries(recovery_study PRIVATE ivory_study gflags glog::glog)
add_test(NAME recovery_study_quick
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/recovery_study_test.sh $<TARGET_FILE:recovery_study>)
set_tests_properties(recovery_study_quick PROPERTIES TIMEOUT 600)

# The robustness suite (issue 14): ivory_solve's defaults on problems they were not tuned on.
add_executable(robustness_suite robustness_suite.cc)
target_link_libraries(robustness_suite PRIVATE ivory_solver ivory_render ivory_data ivory_model gflags glog::glog)
target_compile_definitions(robustness_suite PRIVATE IVORY_SOLVE_PATH="$<TARGET_FILE:ivory_solve>")
add_dependencies(robustness_suite ivory_solve)
add_test(NAME robustness_suite_quick
         COMMAND robustness_suite --quick --standard_errors=false --threads=2
                 --out=${CMAKE_CURRENT_BINARY_DIR}/robustness_quick)
set_tests_properties(robustness_suite_quick PROPERTIES TIMEOUT 600)

# The dentin-weight derivative on the synthetic incisor against expected finite differences
# (issue 13): the mesh tooth the recovery study fits, too slow for a CI test.
add_executable(shape_gradient_check shape_gradient_check.cc)
target_link_libraries(shape_gradient_check PRIVATE ivory_render ivory_data ivory_model gflags)

# Image statistics for bench/cycles_compare.sh (issue 16): means, their ratio, RMSE.
add_executable(image_compare image_compare.cc)
target_link_libraries(image_compare PRIVATE ivory_data)
add_executable(cycles_scenes cycles_scenes.cc)
target_link_libraries(cycles_scenes PRIVATE ivory_data gflags)

# The Blender export renders what ivory renders (tests/blender_render_test.sh, here because it
# uses cycles_scenes and no sanitizer build has bench/; Blender from scripts/install-deps.sh).
add_test(NAME blender_export_renders_the_same_image
         COMMAND ${PROJECT_SOURCE_DIR}/tests/blender_render_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(blender_export_renders_the_same_image PROPERTIES TIMEOUT 600)
