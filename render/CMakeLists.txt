ivory_module(render ivory_data ivory_model embree TBB::tbb glog::glog)
# The program's target name differs from the library's; its file is still ivory_render.
add_executable(ivory_render_main render_main.cc)
set_target_properties(ivory_render_main PROPERTIES OUTPUT_NAME ivory_render)
target_link_libraries(ivory_render_main PRIVATE ivory_render gflags glog::glog)
