# sundials: SUNDIALS CVODE (BDF and Adams) behind slidelink::Integrator, the
# library baseline for the work-precision benchmark. Debian package:
# libsundials-dev (SUNDIALS 6.4 on Debian 12; the SUNContext API needs >= 6).
# Added after app/ so it can hand its integrators to the slidelink executable.
if(NOT SLIDELINK_SUNDIALS)
  return()
endif()
# Plain find_library: Debian's SUNDIALSConfig.cmake drags in MPI, hypre and PETSc targets.
find_path(SUNDIALS_INCLUDE_DIR cvode/cvode.h)
# The static archives first: a shared libsundials_cvode is loaded and relocated
# at every start-up, though only cvode_* runs use it (docs/performance-notes.md).
find_library(SUNDIALS_CVODE_LIBRARY NAMES libsundials_cvode.a sundials_cvode)
find_library(SUNDIALS_NVECSERIAL_LIBRARY NAMES libsundials_nvecserial.a sundials_nvecserial)
# No SUNMatrix or SUNLinSol library: the Newton systems are solved by our own
# SUNMatrix (the band blocks M, D, K) and direct linear solver (one banded
# N x N LU, cvode_integrator.hpp).
if(NOT SUNDIALS_INCLUDE_DIR OR NOT SUNDIALS_CVODE_LIBRARY OR NOT SUNDIALS_NVECSERIAL_LIBRARY)
  message(WARNING "SUNDIALS CVODE not found (apt-get install libsundials-dev): building without "
                  "cvode_bdf/cvode_adams. Configure with -DSLIDELINK_SUNDIALS=OFF to silence this.")
  return()
endif()

add_library(slidelink_sundials STATIC cvode_integrator.cpp)
target_include_directories(slidelink_sundials PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(slidelink_sundials SYSTEM PRIVATE ${SUNDIALS_INCLUDE_DIR})
target_link_libraries(slidelink_sundials
  PUBLIC slidelink_core
  PRIVATE ${SUNDIALS_CVODE_LIBRARY} ${SUNDIALS_NVECSERIAL_LIBRARY})
target_compile_definitions(slidelink_sundials INTERFACE SLIDELINK_HAVE_SUNDIALS)
set_target_properties(slidelink_sundials PROPERTIES POSITION_INDEPENDENT_CODE ON)  # also in the render module

# The executable registers cvode_bdf/cvode_adams at start-up (run_cli, app/cli.cpp).
if(TARGET slidelink)
  target_link_libraries(slidelink PRIVATE slidelink_sundials)
endif()
if(TARGET slidelink_draw)  # its own core, so its own registry (app/cmd_render.cpp)
  target_link_libraries(slidelink_draw PRIVATE slidelink_sundials)
endif()
