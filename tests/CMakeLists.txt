include(GoogleTest)

# The test files are compiled at -O1: they drive the libraries (built as configured, -O3 in Release),
# and their own code is assertions and set-up, where -O3 costs compile time and buys nothing.
set(QUADTRACK_TEST_OPTIONS $<$<CONFIG:Release>:-O1>)

# Unit and closed-loop tests of the library, one file per component.
add_executable(quadtrack_tests
  test_main.cpp
  test_rotations.cpp test_lagrangian.cpp test_plant.cpp test_integrator.cpp test_reference.cpp
  test_hinf.cpp test_mpc.cpp test_closed_loop.cpp test_scenario_io.cpp test_baseline.cpp
  test_hinf_synthesis.cpp test_l2gain.cpp test_controllers.cpp test_sweep.cpp test_wind.cpp test_outputs.cpp test_registry.cpp
  test_saturation.cpp test_design.cpp test_timing.cpp test_qp.cpp test_sensitivity.cpp test_inputs.cpp test_envelope.cpp test_rotorpy.cpp test_inner_core.cpp test_core_cascade.cpp test_core_spread.cpp
  test_flight_hooks.cpp test_yaw_tracking.cpp test_pil_stacks.cpp test_drag_feedforward.cpp)
target_link_libraries(quadtrack_tests PRIVATE qt_io qt_l2gain qt_core qt_hooks GTest::gtest)
target_compile_definitions(quadtrack_tests PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(quadtrack_tests DISCOVERY_TIMEOUT 60)

# Counts heap allocations with a replaced global operator new, so it has its own binary.
add_executable(quadtrack_alloc_tests test_allocations.cpp)
target_link_libraries(quadtrack_alloc_tests PRIVATE qt_io GTest::gtest GTest::gtest_main)
target_compile_definitions(quadtrack_alloc_tests PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(quadtrack_alloc_tests DISCOVERY_TIMEOUT 60)

# The CLI contract, run against the built binary.
add_executable(quadtrack_cli_tests test_cli.cpp test_bad_inputs.cpp test_faults.cpp test_ownership.cpp test_seal.cpp
  test_campaign_state.cpp test_pil_report.cpp test_merge_forgery.cpp test_cost.cpp)
target_link_libraries(quadtrack_cli_tests PRIVATE qt_io GTest::gtest GTest::gtest_main)
target_compile_definitions(quadtrack_cli_tests PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           QUADTRACK_BIN="$<TARGET_FILE:quadtrack>")
add_dependencies(quadtrack_cli_tests quadtrack)
# A hang (a FIFO read, a lost child) must fail the test, not stall CI.
gtest_discover_tests(quadtrack_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The files people open elsewhere (.mat, the offline HTML pages, the animation), read back by scipy,
# h5py and headless Chromium: pytest against the built CLI.
if(DEFINED ENV{QUADTRACK_PYTHON})
  set(_outputs_python $ENV{QUADTRACK_PYTHON})
else()
  set(_outputs_python /usr/bin/python3)
endif()
add_test(NAME Outputs.pytest
         COMMAND ${_outputs_python} -m pytest -q -p no:cacheprovider -p pytest_tmp ${CMAKE_CURRENT_SOURCE_DIR}/outputs)
# COST: start it first, so that its ~50 s (mostly Chromium parsing plotly.js) overlaps the short tests.
set_tests_properties(Outputs.pytest PROPERTIES TIMEOUT 900 COST 10000
  ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR};QUADTRACK_BIN=$<TARGET_FILE:quadtrack>;QUADTRACK_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# `quadtrack campaign slurm --submit` against a real single-node Slurm started by the test (root, Debian's
# slurmctld, slurmd, munge). It reports itself skipped (77) where the daemons cannot start, unless
# QUADTRACK_REQUIRE_SLURM=1 (scripts/test.sh as root, i.e. CI). COST: start it early; most of its ~25 s is
# Slurm's scheduling latency, which overlaps the other tests.
add_test(NAME Slurm.campaign
         COMMAND ${_outputs_python} ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_campaign.py $<TARGET_FILE:quadtrack>)
set_tests_properties(Slurm.campaign PROPERTIES TIMEOUT 900 COST 8000 SKIP_RETURN_CODE 77)

# A scenario key declared at start-up, followed through the loader, the writer and the schema: its own
# binary, so that the other tests see the schema as shipped.
add_executable(quadtrack_schema_key_tests test_schema_key.cpp)
target_link_libraries(quadtrack_schema_key_tests PRIVATE qt_io GTest::gtest GTest::gtest_main)
gtest_discover_tests(quadtrack_schema_key_tests DISCOVERY_TIMEOUT 60)

# The scenario loader and writer stay small: a key is read and written through its declaration's binding
# (experiments/schema.cpp), not by code of its own.
add_test(NAME Style.ScenarioLoaderAndWriterStaySmall
         COMMAND ${_outputs_python} ${PROJECT_SOURCE_DIR}/tools/source_size.py --max-lines 800 --max-function 150
                 ${PROJECT_SOURCE_DIR}/src/io/scenario_loader.cpp ${PROJECT_SOURCE_DIR}/src/io/scenario_writer.cpp)

# Randomised tests of the loader and the controllers; scripts/test.sh also builds and runs them under
# AddressSanitizer + UndefinedBehaviorSanitizer (-DQUADTRACK_SANITIZE=ON).
add_executable(quadtrack_fuzz_tests test_fuzz.cpp)
target_link_libraries(quadtrack_fuzz_tests PRIVATE qt_io GTest::gtest GTest::gtest_main)
target_compile_definitions(quadtrack_fuzz_tests PRIVATE QUADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(quadtrack_fuzz_tests DISCOVERY_TIMEOUT 60)

foreach(t quadtrack_tests quadtrack_alloc_tests quadtrack_cli_tests quadtrack_fuzz_tests quadtrack_schema_key_tests)
  target_compile_options(${t} PRIVATE ${QUADTRACK_TEST_OPTIONS})
endforeach()
if(QUADTRACK_PCH)
  target_precompile_headers(quadtrack_tests PRIVATE <gtest/gtest.h> ${QUADTRACK_PCH_HEADERS})
  foreach(t quadtrack_alloc_tests quadtrack_cli_tests)
    target_precompile_headers(${t} REUSE_FROM quadtrack_tests)
  endforeach()
  # Its own: REUSE_FROM makes a target depend on the other one, and the sanitizer build compiles only
  # the fuzz tests.
  target_precompile_headers(quadtrack_fuzz_tests PRIVATE <gtest/gtest.h> ${QUADTRACK_PCH_HEADERS})
endif()

# The firmware core cross-built for the STM32F405's Cortex-M4F: no soft-double helpers, no heap or
# exceptions linked, flash and RAM within the issue's budget (tests/firmware/check_image.sh).
add_test(NAME Firmware.CrossBuildLinksNoSoftDoubleAndFits
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/firmware/check_image.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/firmware)
set_tests_properties(Firmware.CrossBuildLinksNoSoftDoubleAndFits PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                     FIXTURES_SETUP firmware_images)
# A short processor-in-the-loop flight on QEMU's mps2-an386 against the host's plant, and its failure modes
# (tests/firmware/pil_flight.sh): the images come from the cross-build above.
add_test(NAME Firmware.PilFlightMeetsTheTargetsAndFailsCleanly
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/firmware/pil_flight.sh $<TARGET_FILE:quadtrack> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/firmware ${CMAKE_BINARY_DIR}/pil_flight_scratch)
# Its checks count the PIL sessions' folders and the emulators running the PIL image on this machine, so no
# other PIL flight of this test set runs beside it (RESOURCE_LOCK).
set_tests_properties(Firmware.PilFlightMeetsTheTargetsAndFailsCleanly PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                     FIXTURES_REQUIRED firmware_images RESOURCE_LOCK pil_emulators)
# Short PIL flights through the core's interface and each flight stack's hook, called as the stack calls it
# (tests/firmware/pil_hooks.sh, whose top names its limits).
add_test(NAME Firmware.PilThroughEachHookMeetsTheTargets
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/firmware/pil_hooks.sh $<TARGET_FILE:quadtrack> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR}/firmware ${CMAKE_BINARY_DIR}/pil_hooks_scratch)
set_tests_properties(Firmware.PilThroughEachHookMeetsTheTargets PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                     FIXTURES_REQUIRED firmware_images RESOURCE_LOCK pil_emulators)
