# Google Benchmark programs: every bench/*_bench.cc.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(_b ${_benches})
  get_filename_component(_bn ${_b} NAME_WE)
  add_executable(${_bn} ${_b})
  target_link_libraries(${_bn} PRIVATE ivory_solver ivory_render ivory_data ivory_model benchmark::benchmark)
endforeach()
