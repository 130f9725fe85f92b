# The libFuzzer harnesses: a project of their own, built with clang (Debian's clang and
# libclang-rt-14-dev), AddressSanitizer and UndefinedBehaviorSanitizer, from the library
# sources they exercise (instrumented for coverage; HDF5 and Boost are not):
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++
#   cmake --build build-fuzz -j2
#   build-fuzz/result_file_fuzz -max_total_time=600 -timeout=10 -rss_limit_mb=2048 \
#       build-fuzz/corpus/result_file
# tests/fuzz/fuzz_test.sh does this for a short time in CI; docs/RELIABILITY.md has the figures.
cmake_minimum_required(VERSION 3.20)
project(hopstab_fuzz LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz harnesses need clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

set(src ${CMAKE_CURRENT_SOURCE_DIR}/../../lib)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(Threads REQUIRED)

set(san -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(-Wall -Wextra ${san} -fsanitize=fuzzer-no-link)
add_link_options(${san})

file(GLOB io_srcs CONFIGURE_DEPENDS ${src}/io/*.cpp)
add_library(fuzz_lib STATIC ${io_srcs} ${src}/common/status.cpp ${src}/common/units.cpp
            ${src}/jobs/ini.cpp ${src}/jobs/grid.cpp)
target_include_directories(fuzz_lib PUBLIC ${src} ${HDF5_INCLUDE_DIRS})
target_link_libraries(fuzz_lib PUBLIC ${HDF5_C_LIBRARIES} ${HDF5_HL_LIBRARIES}
                      Boost::program_options Threads::Threads)

foreach(t result_file_fuzz job_file_fuzz)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE fuzz_lib)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
