ivory_module(prepare ivory_data ivory_model)
# OpenCV's core (cv::FileStorage) reads calibration files (camera_import.cc). Debian's
# libopencv-core-dev ships neither a .pc nor a CMake config (those come with libopencv-dev and
# every module), and the root must not find_package(OpenCV) (ARCHITECTURE.md §9): found here.
find_path(IVORY_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(IVORY_OPENCV_CORE_LIBRARY opencv_core REQUIRED)
target_include_directories(ivory_prepare SYSTEM PUBLIC ${IVORY_OPENCV_INCLUDE_DIR})
target_link_libraries(ivory_prepare PUBLIC ${IVORY_OPENCV_CORE_LIBRARY})
# ivory_prepare: a tooth for the scene from segmented solids (issue 17); cameras, photos, lights
# (issue 18).
add_executable(ivory_prepare_main prepare_main.cc photo_preparation_main.cc)
set_target_properties(ivory_prepare_main PROPERTIES OUTPUT_NAME ivory_prepare)
target_link_libraries(ivory_prepare_main PRIVATE ivory_prepare gflags glog::glog)
# Tests that render their own photos (issue 18): the renderer for them only, not the program.
target_link_libraries(highlight_mask_test PRIVATE ivory_render)
target_link_libraries(light_calibration_test PRIVATE ivory_render)
# A synthetic capture written out as a real rig gives it, and the prepared photos compared with
# the synthetic ones (issue 18; scripts/real_capture_demo.sh).
add_executable(ivory_real_capture real_capture_main.cc)
target_link_libraries(ivory_real_capture PRIVATE ivory_prepare gflags)
add_dependencies(scene_assembly_test ivory_prepare_main)  # it runs the program
# The stored renders of highlight_mask_test's incisor crown (too noisy to render in a test).
target_compile_definitions(highlight_mask_test PRIVATE
                           IVORY_HIGHLIGHT_TESTDATA="${CMAKE_CURRENT_SOURCE_DIR}/testdata")
