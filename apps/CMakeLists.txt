file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hopstab/*.cpp)
if(cli_srcs)
add_executable(hopstab ${cli_srcs})
target_link_libraries(hopstab PRIVATE hopstab_jobs)
# `cmake --install build --prefix ~/.local` puts hopstab on a user's PATH without root; the
# Python scripts go to share/hopstab/scripts, where `hopstab report` looks for them.
include(GNUInstallDirs)
install(TARGETS hopstab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scripts/ DESTINATION ${CMAKE_INSTALL_DATADIR}/hopstab/scripts
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
endif()
