# core: the simulator. Eigen and nlohmann-json only.
add_library(slidelink_core STATIC
  profile.cpp drive.cpp element.cpp model.cpp kinematics.cpp mesh.cpp band.cpp
  assemble.cpp shape.cpp segment.cpp statics.cpp integrator.cpp galpha.cpp dopri.cpp radau.cpp
  simulate.cpp joint_forces.cpp load.cpp csv.cpp atomic_file.cpp
  spectral/basis.cpp spectral/galerkin.cpp spectral/collocation.cpp spectral/simulate.cpp spectral/forces.cpp)
target_include_directories(slidelink_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(slidelink_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
# Position-independent: the render module carries its own copy (app/CMakeLists.txt).
# No semantic interposition, so GCC inlines across core as under -fPIE (fig07
# simulate time unchanged: docs/performance-notes.md).
set_target_properties(slidelink_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(slidelink_core PRIVATE -fno-semantic-interposition)
target_sources(slidelink_core PRIVATE convergence.cpp)  # observed order, Richardson, error metrics (issue 4)
target_sources(slidelink_core PRIVATE modal.cpp)  # exact modal time reference for LTI runs (issue 4)
