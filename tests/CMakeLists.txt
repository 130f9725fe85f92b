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

# The write fault injector the CLI tests preload (tests/support/fail_pwrite.c).
add_library(hopstab_fail_pwrite SHARED support/fail_pwrite.c)
target_link_libraries(hopstab_fail_pwrite PRIVATE ${CMAKE_DL_LIBS})

# CLI-level tests (Python unittest driving the hopstab binary; Debian's python3 has h5py).
# Each tests/cli/test_*.py is one ctest test; they find the binary via HOPSTAB_BINARY.
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.py)
foreach(t ${cli_tests})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME cli_${name} COMMAND /usr/bin/python3 -m unittest -v ${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/cli)
  set_tests_properties(cli_${name} PROPERTIES TIMEOUT 600
    ENVIRONMENT "HOPSTAB_BINARY=${PROJECT_BINARY_DIR}/apps/hopstab;HOPSTAB_SOURCE_DIR=${PROJECT_SOURCE_DIR};HOPSTAB_FAULT_LIB=$<TARGET_FILE:hopstab_fail_pwrite>")
endforeach()

# Shell-level tests (e.g. the Slurm launcher); exit 77 = skipped (printed, never silent).
file(GLOB sh_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.sh)
foreach(t ${sh_tests})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME sh_${name} COMMAND bash ${t} ${PROJECT_BINARY_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(sh_${name} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()
