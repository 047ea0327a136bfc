# slidelink serve in headless Chromium (issue 15): Debian's chromium driven by
# puppeteer-core from tests/browser/node_modules (tools/test.sh runs npm ci
# here). Skipped, with the reason, when one is missing, unless
# SLIDELINK_REQUIRE_BROWSER is set (CI). Serial: it measures latency and fps.
add_test(NAME browser.serve
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE:slidelink>
                 ${PROJECT_SOURCE_DIR}/cases/fig07_deploy_rotate.json ${PROJECT_SOURCE_DIR}/artifacts)
set_tests_properties(browser.serve PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/render/lsan.supp:print_suppressions=0")
