# Google Benchmark binaries; results go to docs/PERFORMANCE.md (scripts/bench.sh).
find_package(benchmark REQUIRED)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hopstab_jobs benchmark::benchmark)
endforeach()
