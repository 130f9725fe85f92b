cmake_minimum_required(VERSION 3.20)
project(hopstab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(TBB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(NLopt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(Threads REQUIRED)

# The git revision goes into every result file's provenance.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE HOPSTAB_GIT_REV OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT HOPSTAB_GIT_REV)
  set(HOPSTAB_GIT_REV "unknown")
endif()

add_subdirectory(lib)
add_subdirectory(apps)

option(HOPSTAB_BUILD_TESTS "Build the test suite" ON)
if(HOPSTAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
option(HOPSTAB_BUILD_BENCH "Build the benchmarks" ON)
if(HOPSTAB_BUILD_BENCH)
  add_subdirectory(bench)
endif()
