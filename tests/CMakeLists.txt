# One GoogleTest binary per folder (tests mirror lib/); new *_test.cpp files are picked up by
# the glob. CLI-level tests (tests/cli, tests/*.sh) run the installed hopstab binary.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${test_dirs})
  if(IS_DIRECTORY ${dir})
    get_filename_component(name ${dir} NAME)
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*_test.cpp)
    if(srcs)
      add_executable(test_${name} ${srcs})
      target_link_libraries(test_${name} PRIVATE hopstab_jobs GTest::gtest_main)
      target_compile_definitions(test_${name} PRIVATE
        HOPSTAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        HOPSTAB_BINARY="${PROJECT_BINARY_DIR}/apps/hopstab")
      gtest_discover_tests(test_${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                           DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
      if(TARGET hopstab)
        add_dependencies(test_${name} hopstab)
      endif()
    endif()
  endif()
endforeach()
