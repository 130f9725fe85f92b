# Each layer is a target; a layer links only the layers below it, so an upward include fails to
# link (see docs/ARCHITECTURE.md):
#   common < hybrid < models < poincare < control < analyses < packages < io < jobs < apps
# `models` is the model interface only; each model is a package folder lib/packages/<name>/
# (its model, capabilities and model-specific analyses) registered by one line in
# packages/registry.cpp. New source files are picked up by the globs.
# A layer with no sources yet is an INTERFACE target, so the graph stays the same as it grows.
function(hopstab_layer name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(srcs)
    add_library(hopstab_${name} STATIC ${srcs})
    set(kind PUBLIC)
  else()
    add_library(hopstab_${name} INTERFACE)
    set(kind INTERFACE)
  endif()
  target_link_libraries(hopstab_${name} ${kind} ${ARGN})
  set(kind_${name} ${kind} PARENT_SCOPE)
endfunction()

file(GLOB common_srcs CONFIGURE_DEPENDS common/*.cpp)
add_library(hopstab_common STATIC ${common_srcs})
target_include_directories(hopstab_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hopstab_common PUBLIC Eigen3::Eigen)
target_compile_definitions(hopstab_common PRIVATE HOPSTAB_GIT_REV="${HOPSTAB_GIT_REV}"
                           HOPSTAB_VERSION="${PROJECT_VERSION}")

# The engine itself is a header template (the model's flow inlines into the stepper).
hopstab_layer(hybrid hopstab_common Boost::boost)

hopstab_layer(models hopstab_hybrid)

hopstab_layer(poincare hopstab_models)

hopstab_layer(control hopstab_poincare NLopt::nlopt PkgConfig::IPOPT)

hopstab_layer(analyses hopstab_control)

# Model packages: lib/packages/<name>/*.cpp plus the registry (lib/packages/*.cpp).
file(GLOB package_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/packages/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/packages/*/*.cpp)
add_library(hopstab_packages STATIC ${package_srcs})
target_link_libraries(hopstab_packages PUBLIC hopstab_analyses)
# The engine's stepper is instantiated in the packages. GCC 12 vectorises Odeint's small
# stage loops badly (store-forwarding stalls): measured on the SLIP map at rtol 1e-8,
# 6.25 us -> 5.2-5.6 us without tree vectorisation (docs/PERFORMANCE.md).
target_compile_options(hopstab_packages PRIVATE -fno-tree-vectorize)

# HDF5 is linked statically where Debian ships the archive (libhdf5-dev does): the shared
# library pulls in libcurl (its read-only S3 driver) with some 30 further libraries, and
# loading them cost about 15 ms of every run's start-up here, most of a short sweep's fixed
# cost (docs/PERFORMANCE.md). The archive's objects hopstab uses need only szip, zlib and libm.
option(HOPSTAB_STATIC_HDF5 "Link HDF5 statically when libhdf5.a is available" ON)
set(hopstab_hdf5_libs ${HDF5_C_LIBRARIES} ${HDF5_HL_LIBRARIES})
if(HOPSTAB_STATIC_HDF5)
  get_filename_component(hdf5_dir "${HDF5_C_LIBRARY_hdf5}" DIRECTORY)
  find_library(hdf5_sz_lib NAMES sz)
  find_library(hdf5_z_lib NAMES z)
  if(EXISTS "${hdf5_dir}/libhdf5.a" AND EXISTS "${hdf5_dir}/libhdf5_hl.a" AND hdf5_sz_lib AND hdf5_z_lib)
    set(hopstab_hdf5_libs "${hdf5_dir}/libhdf5_hl.a" "${hdf5_dir}/libhdf5.a" ${hdf5_sz_lib}
        ${hdf5_z_lib} ${CMAKE_DL_LIBS} m Threads::Threads)
    message(STATUS "hopstab: HDF5 linked statically from ${hdf5_dir}")
  endif()
endif()
# zlib's CRC-32 for the journal records and the file seal (io/journal.cpp).
find_package(ZLIB REQUIRED)
hopstab_layer(io hopstab_common ${hopstab_hdf5_libs} ZLIB::ZLIB)
target_include_directories(hopstab_io ${kind_io} ${HDF5_INCLUDE_DIRS})

hopstab_layer(jobs hopstab_packages hopstab_io Boost::program_options TBB::tbb Threads::Threads)
