# One target per layer; dependencies point one way:
#   math <- model <- {trajectory, control} <- sim <- metrics <- experiments <- io <- app
# control/ never sees a trajectory: it is handed setpoints (control/setpoint.hpp) by sim/sampler.
add_library(qt_math math/rotations.cpp math/dare.cpp math/care.cpp math/dense_qp.cpp)
target_include_directories(qt_math PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(qt_math PUBLIC Eigen3::Eigen PRIVATE qt_core)  # W, W⁻¹: the firmware core's, in double

add_library(qt_model model/vehicle.cpp model/lagrangian.cpp model/plant.cpp model/actuator.cpp model/presets.cpp
                     model/disturbance.cpp
                     model/wind.cpp)
target_link_libraries(qt_model PUBLIC qt_math PRIVATE qt_core)  # C(η, η̇): the firmware core's, in double

add_library(qt_trajectory trajectory/reference.cpp trajectory/waypoints.cpp)
target_link_libraries(qt_trajectory PUBLIC qt_model)

add_library(qt_control control/hinf_gains.cpp control/hinf_synthesis.cpp control/hinf_design.cpp control/underactuated_hinf.cpp
                       control/xy_mpc.cpp control/prefilter.cpp control/cascade.cpp control/drag_feedforward.cpp
                       control/baseline.cpp control/thrust_attitude.cpp control/cascade_pid.cpp
                       control/geometric_se3.cpp control/virtual_vehicle.cpp control/controller.cpp
                       control/core_params.cpp control/cascade_f32.cpp control/core_horizons.cpp
                       control/core_c_n6_u3.cpp control/core_c_n15_u5.cpp control/yaw_tracking.cpp)
target_link_libraries(qt_control PUBLIC qt_model qt_core_c)  # setpoints in, body commands out: no trajectory
# The core's qt_core.cpp compiled for (N2, Nu) = (15, 5) under its own names (the file says how): it sets the
# horizons before any header, so no precompiled header goes first; no heap inside Eigen, as qt_core_c.
set_source_files_properties(control/core_c_n15_u5.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON
                            COMPILE_DEFINITIONS EIGEN_NO_MALLOC)

add_library(qt_sim sim/simulator.cpp sim/sampler.cpp)
target_link_libraries(qt_sim PUBLIC qt_control qt_trajectory)
# The L2-gain check of the closed loop (`quadtrack l2gain`): a verification tool beside the pipeline, and
# the slowest file to compile, so only what uses it links it (the CLI and the unit tests).
add_library(qt_l2gain sim/l2gain.cpp)
target_link_libraries(qt_l2gain PUBLIC qt_sim)

add_library(qt_metrics metrics/metrics.cpp)
target_link_libraries(qt_metrics PUBLIC qt_sim)

# Experiments: scenarios as data, the controller registry, runs and batches on a thread pool, tuning
# protocols, campaigns (sampling, statistics). No files, no YAML: that is io/.
add_library(qt_experiments experiments/scenario.cpp experiments/schema.cpp experiments/controllers.cpp experiments/gains.cpp experiments/design.cpp
                           experiments/runner.cpp experiments/tuning.cpp experiments/compare.cpp
                           experiments/campaign.cpp experiments/report_data.cpp experiments/timing.cpp
                           experiments/sensitivity.cpp experiments/env.cpp experiments/env_batch.cpp)
find_package(Threads REQUIRED)
target_link_libraries(qt_experiments PUBLIC qt_metrics nlohmann_json::nlohmann_json Threads::Threads)

add_library(qt_io io/scenario_loader.cpp io/scenario_checks.cpp io/yaml_reader.cpp io/scenario_writer.cpp io/outputs.cpp io/seal.cpp io/process.cpp
                  io/compare_report.cpp io/campaign_files.cpp io/mat_file.cpp io/pil.cpp io/pil_stacks.cpp)
# MATLAB .mat output through Debian's libmatio (libmatio-dev); without it `--mat` says how to get it.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(MATIO QUIET IMPORTED_TARGET matio)
endif()
if(MATIO_FOUND)
  # Its headers only: io/mat_file.cpp loads the library with dlopen when a .mat file is first written (its
  # HDF5 dependencies would cost every process ~15 ms at start), by the soname of the library found here.
  target_include_directories(qt_io PRIVATE ${MATIO_INCLUDE_DIRS})
  target_link_libraries(qt_io PRIVATE ${CMAKE_DL_LIBS})
  set(_matio_soname libmatio.so)
  foreach(_lib ${MATIO_LINK_LIBRARIES})
    get_filename_component(_real "${_lib}" REALPATH)
    get_filename_component(_name "${_real}" NAME)
    if(_name MATCHES "^(libmatio\\.so\\.[0-9]+)")
      set(_matio_soname ${CMAKE_MATCH_1})
    endif()
  endforeach()
  set_source_files_properties(io/mat_file.cpp PROPERTIES COMPILE_DEFINITIONS
                              "QUADTRACK_HAVE_MATIO;QUADTRACK_MATIO_SONAME=\"${_matio_soname}\"")
  message(STATUS "quadtrack: .mat output with libmatio ${MATIO_VERSION} (${_matio_soname}, loaded on first use)")
else()
  message(STATUS "quadtrack: libmatio not found; --mat will report that it is missing")
endif()
# The manifest of every result directory names the tool's release, its git description and its commit. They
# are read at every build (cmake/build_identity.cmake), so a commit or an edit after configuring still shows.
find_package(Git QUIET)
set(_identity_cpp ${CMAKE_CURRENT_BINARY_DIR}/build_identity.cpp)
add_custom_target(qt_build_identity
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${_identity_cpp} -DRELEASE=${PROJECT_VERSION}
          -DGIT=${GIT_EXECUTABLE} -P ${PROJECT_SOURCE_DIR}/cmake/build_identity.cmake
  BYPRODUCTS ${_identity_cpp}
  COMMENT "quadtrack: reading the build's identity from git" VERBATIM)
target_sources(qt_io PRIVATE ${_identity_cpp})
add_dependencies(qt_io qt_build_identity)
target_link_libraries(qt_io PUBLIC qt_experiments yaml-cpp nlohmann_json::nlohmann_json)
# The hooks' message structs (firmware/hooks/), which a PIL flight through a hook fills as the stack would.
target_include_directories(qt_io PUBLIC ${PROJECT_SOURCE_DIR}/firmware/hooks)

if(QUADTRACK_PCH)
  target_precompile_headers(qt_math PRIVATE ${QUADTRACK_PCH_HEADERS})
  foreach(t qt_model qt_trajectory qt_control qt_sim qt_l2gain qt_metrics qt_experiments qt_io)
    target_precompile_headers(${t} REUSE_FROM qt_math)
  endforeach()
endif()

if(QUADTRACK_SANITIZE)
  # The sanitizer build exists for the fuzz tests (the loader on mutated files, every controller's update).
  # These files are off those paths — the offline H∞ synthesis and weight design (the loader calls the
  # synthesis only for general weights, which no shipped scenario uses), the CARE behind it, the reports —
  # and are the slowest to compile instrumented: still sanitized, just not optimised. (They skip the
  # precompiled header, which was made at the build's -O1 and which GCC will not mix with -O0.)
  set(_off_fuzz_paths control/hinf_synthesis.cpp control/hinf_design.cpp math/care.cpp experiments/gains.cpp
                      experiments/design.cpp experiments/report_data.cpp experiments/sensitivity.cpp io/compare_report.cpp)
  set_property(SOURCE ${_off_fuzz_paths} APPEND PROPERTY COMPILE_OPTIONS -O0)
  set_property(SOURCE ${_off_fuzz_paths} PROPERTY SKIP_PRECOMPILE_HEADERS ON)
endif()
