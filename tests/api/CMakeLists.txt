# The HTTP API from outside, against a real tessera-server on a free port
# (label api): schemathesis generating requests from api/openapi.yaml, and
# the README's curl examples run as they are written.
if(NOT TARGET tessera-server)
  return()
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(TESSERA_VENV /opt/tessera-venv CACHE PATH
  "the Python environment with schemathesis that deploy/install-deps.sh makes")

add_test(NAME api_schemathesis
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/schemathesis_test.py
    --bin-dir $<TARGET_FILE_DIR:tessera-server> --source-dir ${CMAKE_SOURCE_DIR}
    --schemathesis ${TESSERA_VENV}/bin/schemathesis
    --work ${CMAKE_CURRENT_BINARY_DIR}/schemathesis)
add_test(NAME api_readme_examples
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/readme_examples_test.py
    --bin-dir $<TARGET_FILE_DIR:tessera-server> --source-dir ${CMAKE_SOURCE_DIR}
    --work ${CMAKE_CURRENT_BINARY_DIR}/readme_examples)
set_tests_properties(api_schemathesis api_readme_examples PROPERTIES LABELS api TIMEOUT 120)
