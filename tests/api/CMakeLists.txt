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
set(TESSERA_TOOLS_DIR /var/cache/tessera/tools CACHE PATH
  "where deploy/install-deps.sh installs the tools it builds with Go (buf among them)")
add_test(NAME api_connect_client
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/connect_client_test.py
    --bin-dir $<TARGET_FILE_DIR:tessera-server> --source-dir ${CMAKE_SOURCE_DIR}
    --buf ${TESSERA_TOOLS_DIR}/bin/buf
    --work ${CMAKE_CURRENT_BINARY_DIR}/connect_client)
set_tests_properties(api_schemathesis api_readme_examples api_connect_client
  PROPERTIES LABELS api TIMEOUT 120)
set_tests_properties(api_connect_client PROPERTIES SKIP_RETURN_CODE 77)
