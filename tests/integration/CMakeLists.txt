# End-to-end tests of the `gist` command on small generated stores.
add_test(NAME cli.generate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/generate_cli_test.sh $<TARGET_FILE:gist>)
set_tests_properties(cli.generate PROPERTIES LABELS integration TIMEOUT 300)

# The core builds as a project of its own with only Eigen, OpenCV and
# nlohmann-json, and an #include of simulator code from core fails to compile.
add_test(NAME core_builds_alone
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/core_builds_alone_test.sh
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/core_alone)
set_tests_properties(core_builds_alone PROPERTIES LABELS integration TIMEOUT 600)

add_test(NAME cli.render COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render_cli_test.sh $<TARGET_FILE:gist>)
set_tests_properties(cli.render PROPERTIES LABELS integration TIMEOUT 600)

# cli.map generates, renders (every 60th frame) and maps ci-small seed 1 into
# ci_small/{store,cap,map} and keeps them: the ci_small_map fixture, which
# cli.route, cli.search, cli.localize and web.e2e read (never write) instead
# of each making the same bundle again.
set(GIST_CI_SMALL ${CMAKE_CURRENT_BINARY_DIR}/ci_small)
add_test(NAME cli.map COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/map_cli_test.sh $<TARGET_FILE:gist> ${GIST_CI_SMALL})
set_tests_properties(cli.map PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_SETUP ci_small_map)

# cli.bench keeps its first ci-small bench folder: the ci_small_bench fixture
# that cli.tasks exports a task pack from and scores submissions against.
set(GIST_CI_SMALL_BENCH ${CMAKE_CURRENT_BINARY_DIR}/ci_small_bench)
add_test(NAME cli.bench COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_cli_test.sh $<TARGET_FILE:gist> ${CMAKE_CURRENT_SOURCE_DIR}/bench_ci_small_bounds.json ${GIST_CI_SMALL_BENCH})
set_tests_properties(cli.bench PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_SETUP ci_small_bench)
add_test(NAME cli.tasks COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tasks_cli_test.sh $<TARGET_FILE:gist> ${GIST_CI_SMALL_BENCH})
set_tests_properties(cli.tasks PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_REQUIRED ci_small_bench)

add_test(NAME cli.search COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/search_cli_test.sh $<TARGET_FILE:gist> ${GIST_CI_SMALL}/map)
set_tests_properties(cli.search PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_REQUIRED ci_small_map)
add_test(NAME cli.localize COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/localize_cli_test.sh $<TARGET_FILE:gist> ${GIST_CI_SMALL}/map ${GIST_CI_SMALL}/cap)
set_tests_properties(cli.localize PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_REQUIRED ci_small_map)
add_test(NAME cli.route COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/route_cli_test.sh $<TARGET_FILE:gist> ${GIST_CI_SMALL}/map)
set_tests_properties(cli.route PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_REQUIRED ci_small_map)
add_test(NAME cli.judge COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/judge_cli_test.sh $<TARGET_FILE:gist> ${GIST_CI_SMALL}/map ${GIST_CI_SMALL}/store)
set_tests_properties(cli.judge PROPERTIES LABELS integration TIMEOUT 900 FIXTURES_REQUIRED ci_small_map)
add_test(NAME cli.llm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/llm_cli_test.sh $<TARGET_FILE:gist>)
set_tests_properties(cli.llm PROPERTIES LABELS integration TIMEOUT 900)

# gist serve's page in Debian's headless Chromium (tests/web): needs
# /usr/bin/chromium (install-deps.sh) and tests/web/node_modules
# (scripts/install-node-deps.sh, which the test runs; fast when present).
add_test(NAME web.e2e COMMAND bash ${PROJECT_SOURCE_DIR}/tests/web/web_e2e_test.sh $<TARGET_FILE:gist>
                                    ${CMAKE_CURRENT_BINARY_DIR}/web_shots ${GIST_CI_SMALL}/map)
set_tests_properties(web.e2e PROPERTIES LABELS "web;integration" TIMEOUT 300 FIXTURES_REQUIRED ci_small_map)
# Sweeps: GNU parallel (cli.sweep), then the same sweep as a Slurm job array
# on a single-node Slurm the test starts (cli.sweep_slurm); they share one
# rendered ci-small capture.
add_test(NAME cli.sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_cli_test.sh $<TARGET_FILE:gist> ${CMAKE_CURRENT_BINARY_DIR}/sweep_ci)
set_tests_properties(cli.sweep PROPERTIES LABELS integration TIMEOUT 600 FIXTURES_SETUP sweep_ci)
add_test(NAME cli.sweep_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_slurm_test.sh $<TARGET_FILE:gist> ${CMAKE_CURRENT_BINARY_DIR}/sweep_ci)
set_tests_properties(cli.sweep_slurm PROPERTIES LABELS integration TIMEOUT 300 FIXTURES_REQUIRED sweep_ci RUN_SERIAL TRUE)
# The bad-input catalogue: wrong flags, damaged captures and bundles, absurd
# specs, foreign output folders; exit code, message, nothing written.
add_test(NAME cli.bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_cli_test.sh $<TARGET_FILE:gist> ${GIST_CI_SMALL})
set_tests_properties(cli.bad_input PROPERTIES LABELS integration TIMEOUT 600 FIXTURES_REQUIRED ci_small_map)
