cmake_minimum_required(VERSION 3.18)
project(ivory LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# AddressSanitizer + UndefinedBehaviorSanitizer build of everything but the benchmarks
# (scripts/sanitize.sh, run by the test command). UB aborts the test that hits it.
option(IVORY_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(IVORY_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
if(IVORY_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
if(IVORY_SANITIZE OR IVORY_FUZZ)
  # Eigen assumes glibc's malloc is 16-byte aligned, except under ASan, where it switches to its
  # own aligned allocator; Debian's (uninstrumented) Ceres allocates with plain malloc, and our
  # code would then free those matrices with Eigen's allocator (an ASan report in every
  # GradientChecker test). ASan's malloc is 16-byte aligned too: keep Eigen's assumption.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(IVORY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(Ceres REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
# OpenImageIO's CMake config references openimageio-tools and opencv (ARCHITECTURE.md §9);
# pkg-config avoids both.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)  # solver/convergence_plot's PNG and SVG
# `mpirun -np N ivory_solve` (solver/distributed.h): on when MPI is found, except in the
# sanitizer and fuzz builds (OpenMPI's own allocations would be reported as leaks there).
# MPI's C API from C++ (the project enables no C compiler); not the deprecated C++ bindings.
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND AND NOT IVORY_SANITIZE AND NOT IVORY_FUZZ)
  set(_ivory_mpi_default ON)
else()
  set(_ivory_mpi_default OFF)
endif()
option(IVORY_MPI "Build ivory_solve for mpirun (distributed solve)" ${_ivory_mpi_default})
if(IVORY_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "IVORY_MPI is on but no MPI was found (apt-get install libopenmpi-dev)")
endif()

enable_testing()
include(GoogleTest)

# ivory_module(NAME DEPS...): a static library ivory_NAME from every NAME/*.cc that is neither
# a test (*_test.cc) nor a program (*_main.cc); every NAME/*_test.cc becomes a gtest binary.
function(ivory_module name)
  file(GLOB _all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  set(_lib_srcs)
  set(_test_srcs)
  foreach(_f ${_all})
    if(_f MATCHES "_test\\.cc$")
      list(APPEND _test_srcs ${_f})
    elseif(NOT _f MATCHES "_main\\.cc$")
      list(APPEND _lib_srcs ${_f})
    endif()
  endforeach()
  if(_lib_srcs)
    add_library(ivory_${name} STATIC ${_lib_srcs})
    target_include_directories(ivory_${name} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(ivory_${name} PUBLIC ${ARGN} Threads::Threads)
  else()  # headers only (so far)
    add_library(ivory_${name} INTERFACE)
    target_include_directories(ivory_${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(ivory_${name} INTERFACE ${ARGN} Threads::Threads)
  endif()
  foreach(_t ${_test_srcs})
    get_filename_component(_tn ${_t} NAME_WE)
    add_executable(${_tn} ${_t})
    target_link_libraries(${_tn} PRIVATE ivory_${name} ivory_testing GTest::gtest GTest::gtest_main)
    target_compile_definitions(${_tn} PRIVATE IVORY_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${_tn} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endforeach()
endfunction()

# Small helpers shared by tests (temporary directories, ...).
add_library(ivory_testing INTERFACE)
target_include_directories(ivory_testing INTERFACE ${PROJECT_SOURCE_DIR})

add_subdirectory(model)
add_subdirectory(data)
add_subdirectory(render)
add_subdirectory(solver)
add_subdirectory(prepare)
add_subdirectory(tests)
if(IVORY_FUZZ)
  add_subdirectory(fuzz)
endif()
if(NOT IVORY_SANITIZE AND NOT IVORY_FUZZ)
  add_subdirectory(bench)  # timings and long studies: not what a sanitizer build is for
endif()
