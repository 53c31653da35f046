ivory_module(data ivory_model nlohmann_json::nlohmann_json assimp::assimp PkgConfig::OIIO)
# ivory_export: the scene for Blender Cycles (data/blender_export.h).
add_executable(ivory_export export_main.cc)
target_link_libraries(ivory_export PRIVATE ivory_data gflags glog::glog)
# ivory_image_agreement: two renderers' expected images from independent renders of each.
add_executable(ivory_image_agreement image_agreement_main.cc)
target_link_libraries(ivory_image_agreement PRIVATE ivory_data gflags)
