ivory_module(data ivory_model nlohmann_json::nlohmann_json assimp::assimp PkgConfig::OIIO)
add_executable(ivory_synth synth_main.cc)
target_link_libraries(ivory_synth PRIVATE ivory_data ivory_render gflags glog::glog)
