include(GoogleTest)
# One executable per area keeps rebuilds small; all share testbed_jobs.
foreach(t parser_test scene_files_test sampling_test integrator_test parts_test mis_test photon_test light_sampler_test experiment_config_test medium_test sampler_test pixel_classes_test repeat_stats_test mcmc_test)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE testbed_jobs GTest::gtest_main)
  target_compile_definitions(${t} PRIVATE TESTBED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:testbed>)
set_tests_properties(cli PROPERTIES TIMEOUT 300)

add_test(NAME harness COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/harness_test.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE:testbed>)
set_tests_properties(harness PROPERTIES TIMEOUT 600)

# The atlas's --quick variant (the README's command), rendered once for the two
# tests that read it (each copies it and runs report.py on its copy).
set(atlas_quick_out ${CMAKE_CURRENT_BINARY_DIR}/atlas_quick_out)
add_test(NAME atlas_quick_render COMMAND bash -c "rm -rf '${atlas_quick_out}' && '$<TARGET_FILE:testbed>' --experiment '${CMAKE_SOURCE_DIR}/experiments/configs/atlas.toml' --quick --out '${atlas_quick_out}' -q")
set_tests_properties(atlas_quick_render PROPERTIES TIMEOUT 300 FIXTURES_SETUP atlas_quick_out)

# The atlas's --quick variant and its report (well under a minute).
add_test(NAME atlas_quick COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/atlas_quick_test.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE:testbed> ${atlas_quick_out})
set_tests_properties(atlas_quick PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED atlas_quick_out)

# The atlas page (atlas_page.py) opened in headless Chromium: what it lists, loads and
# shows at one pixel against the EXRs; its screenshot lands in this build folder.
add_test(NAME atlas_page COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/atlas_page_test.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE:testbed> ${CMAKE_CURRENT_BINARY_DIR} ${atlas_quick_out})
set_tests_properties(atlas_page PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED atlas_quick_out)

# The cluster path (experiments/cluster.py, slurm_experiment.sh) under a
# one-node Slurm that the test starts and stops itself: submit, pre-emption,
# a time-limit stop, resubmission, bad input (under a minute).
add_test(NAME slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE:testbed>)
set_tests_properties(slurm PROPERTIES TIMEOUT 600)

# The README's commands (scripts) run beside the other tests: they only read the
# build. The demo's set-up configures and builds it, so the demo runs alone.
add_test(NAME scripts COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(scripts PROPERTIES TIMEOUT 600)
add_test(NAME demo COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(demo PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# Hostile input: input-file gate, cloud reader, EXR header checks, memory budget.
add_executable(hostile_test hostile_test.cpp)
target_link_libraries(hostile_test PRIVATE testbed_jobs GTest::gtest_main)
target_compile_definitions(hostile_test PRIVATE TESTBED_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(hostile_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
# After every gtest_discover_tests above: the costs of the longest discovered cases.
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_SOURCE_DIR}/test_costs.cmake)

# libFuzzer targets (tests/fuzz, own clang build in BUILD/fuzz): a few thousand
# executions each, so they keep building and passing; the long run is
# `tests/run_fuzz.sh --runs 1000000 --out results/fuzz` (README).
add_test(NAME fuzz_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh --runs 3000 --build ${CMAKE_BINARY_DIR}/fuzz)
set_tests_properties(fuzz_smoke PROPERTIES TIMEOUT 900)

# The README's integrator tables against the ParamSpecs (`testbed --list --markdown`).
add_test(NAME readme_tables COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs_test.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE:testbed>)

# An integrator from a folder outside the tree (TESTBED_EXTRA_INTEGRATORS, the
# route integrators/README.md documents) joins the registry tests; a copy
# without its cosine fails the furnace. Configures its own tree, which reuses
# this build's object files where their flags match and compiles the rest.
add_test(NAME extra_integrator COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/extra_integrator_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(extra_integrator PROPERTIES TIMEOUT 900)

# The Python module (experiments/python/) with Debian's pytest, against the CLI:
# load, render, errors, same bits, Ctrl-C, progress, run_experiment, EXR, leaks;
# then the worked example experiments/examples/compare.py at its --quick size.
add_test(NAME python_module COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
set_tests_properties(python_module PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TESTBED_CLI=$<TARGET_FILE:testbed>;TESTBED_SOURCE=${CMAKE_SOURCE_DIR};TESTBED_BUILD=${CMAKE_BINARY_DIR}")
add_test(NAME python_example COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/experiments/examples/compare.py --quick --out ${CMAKE_CURRENT_BINARY_DIR}/python_example/compare.png)
set_tests_properties(python_example PROPERTIES TIMEOUT 120 ENVIRONMENT "TESTBED_BUILD=${CMAKE_BINARY_DIR}")

# The longest tests first (ctest starts the highest COST first), so that on
# two cores they overlap the many short ones instead of ending the run alone.
set_tests_properties(fuzz_smoke scripts harness slurm PROPERTIES COST 1000)
set_tests_properties(extra_integrator PROPERTIES COST 600)
# The two that run alone (RUN_SERIAL) go first, while nothing else is running:
# later, each would wait with one core idle for the longest running test to end.
set_tests_properties(demo python_module PROPERTIES COST 2000)
set_tests_properties(atlas_page cli atlas_quick PROPERTIES COST 500)
set_tests_properties(atlas_quick_render PROPERTIES COST 900)
