# Each layer is a target; a layer links only the layers below it, so an upward include fails to
# link (see docs/ARCHITECTURE.md):
#   common < hybrid < models < poincare < control < analyses < io < jobs < apps
# New source files are picked up by the globs: adding a model is a file pair plus one line in
# models/registry.cpp.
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
# The engine's stepper is instantiated in the models. GCC 12 vectorises Odeint's small stage
# loops badly (store-forwarding stalls): measured on the SLIP map at rtol 1e-8, 6.25 us ->
# 5.2-5.6 us without tree vectorisation (docs/PERFORMANCE.md).
target_compile_options(hopstab_models PRIVATE -fno-tree-vectorize)

hopstab_layer(poincare hopstab_models)

hopstab_layer(control hopstab_poincare NLopt::nlopt PkgConfig::IPOPT)

hopstab_layer(analyses hopstab_control)

hopstab_layer(io hopstab_common ${HDF5_C_LIBRARIES} ${HDF5_HL_LIBRARIES})
target_include_directories(hopstab_io ${kind_io} ${HDF5_INCLUDE_DIRS})

hopstab_layer(jobs hopstab_analyses hopstab_io Boost::program_options TBB::tbb Threads::Threads)
