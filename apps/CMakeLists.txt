file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hopstab/*.cpp)
add_executable(hopstab ${cli_srcs})
target_link_libraries(hopstab PRIVATE hopstab_jobs)
