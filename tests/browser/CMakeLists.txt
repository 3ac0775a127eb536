# The web page in headless Chromium and Firefox (label browser): a real
# tessera-server with synthetic local workers, driven through playwright-core
# and puppeteer-core (installed by deploy/install-deps.sh into
# tests/browser/node_modules) in Debian's /usr/bin/chromium and
# /usr/bin/firefox-esr. Screenshots land in build/browser.
if(NOT (TARGET tessera-server AND TARGET tessera-worker))
  return()
endif()
find_program(TESSERA_NODE node)
if(NOT TESSERA_NODE)
  message(WARNING "node not found: the browser test is not registered (deploy/install-deps.sh installs it)")
  return()
endif()

# The page's calendar layout is pure: node alone runs its test, in UTC so
# that the clock labels it checks are the same everywhere.
add_test(NAME browser_calendar
  COMMAND ${TESSERA_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/calendar_test.mjs)
set_tests_properties(browser_calendar PROPERTIES LABELS unit ENVIRONMENT TZ=UTC TIMEOUT 60)
add_test(NAME browser_page
  COMMAND ${TESSERA_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/page_test.mjs
    --bin $<TARGET_FILE_DIR:tessera-server>
    --source ${CMAKE_SOURCE_DIR}
    --out ${CMAKE_BINARY_DIR}/browser)
set_tests_properties(browser_page PROPERTIES LABELS browser TIMEOUT 150)
add_test(NAME browser_firefox
  COMMAND ${TESSERA_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/firefox_test.mjs
    --bin $<TARGET_FILE_DIR:tessera-server>
    --source ${CMAKE_SOURCE_DIR}
    --out ${CMAKE_BINARY_DIR}/browser)
set_tests_properties(browser_firefox PROPERTIES LABELS browser TIMEOUT 150)
