# `demoseg serve` (issue 8, item 6; docs/serve.md): the HTTP contract against the server as a process, and the
# page in Debian's headless chromium driven over the DevTools protocol (web/test/drive.mjs, node + ws from
# web/node_modules). The browser cases skip (exit 77, with the reason) where chromium, node or npm ci is missing.
add_executable(demoseg_serve_tests test_serve.cpp)
target_link_libraries(demoseg_serve_tests PRIVATE demoseg_test_main demoseg::core Catch2::Catch2
                      nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)
target_compile_definitions(demoseg_serve_tests PRIVATE
  DEMOSEG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DEMOSEG_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
  DEMOSEG_TOOL="$<TARGET_FILE:demoseg_tool>")
add_dependencies(demoseg_serve_tests demoseg_tool)
demoseg_set_warnings(demoseg_serve_tests)
# One at a time: they share the scratch run folder, and a browser each is what two cores can take. One label
# only: catch_discover_tests passes PROPERTIES on flattened, so a "a;b" list would swallow the properties after
# it (RUN_SERIAL was lost that way once, and two cases made the shared run at the same time).
catch_discover_tests(demoseg_serve_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "serve: "
                     PROPERTIES LABELS serve TIMEOUT 1200 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
