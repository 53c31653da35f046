ivory_module(prepare ivory_data ivory_model)
# ivory_prepare: a tooth for the scene from segmented solids (issue 17).
add_executable(ivory_prepare_main prepare_main.cc photo_preparation_main.cc)
set_target_properties(ivory_prepare_main PROPERTIES OUTPUT_NAME ivory_prepare)
target_link_libraries(ivory_prepare_main PRIVATE ivory_prepare gflags glog::glog)
# Tests that render their own photos (issue 18): the renderer for them only, not the program.
target_link_libraries(highlight_mask_test PRIVATE ivory_render)
target_link_libraries(light_calibration_test PRIVATE ivory_render)
