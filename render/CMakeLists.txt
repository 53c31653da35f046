ivory_module(render ivory_data ivory_model embree TBB::tbb glog::glog)
# The program's target name differs from the library's; its file is still ivory_render.
add_executable(ivory_render_main render_main.cc)
set_target_properties(ivory_render_main PROPERTIES OUTPUT_NAME ivory_render)
target_link_libraries(ivory_render_main PRIVATE ivory_render gflags glog::glog)

# ivory_synth renders the photos of a synthetic capture, so it lives above the renderer (the
# layers are model <- data <- render <- solver, with no exception). Its binary stays where it has
# always been, build/data/ivory_synth, which scripts and users call.
add_executable(ivory_synth synth_main.cc)
target_link_libraries(ivory_synth PRIVATE ivory_render ivory_data gflags glog::glog)
set_target_properties(ivory_synth PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/data)
