# The HTTP API from outside, against a real tessera-server on a free port
# (label api): schemathesis generating requests from api/openapi.yaml, and
# the README's curl examples run as they are written, and clients no one here
# wrote (buf curl, grpcio, connect-python), and clients/python installed with
# pip and used.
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
add_test(NAME api_buf_curl
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/buf_curl_test.py
    --bin-dir $<TARGET_FILE_DIR:tessera-server> --source-dir ${CMAKE_SOURCE_DIR}
    --buf ${TESSERA_TOOLS_DIR}/bin/buf
    --work ${CMAKE_CURRENT_BINARY_DIR}/buf_curl)
add_test(NAME api_buf_lint
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/buf_lint_test.py
    --source-dir ${CMAKE_SOURCE_DIR} --buf ${TESSERA_TOOLS_DIR}/bin/buf)
# Debian's python3-grpcio and python3-protobuf are its own Python's, which
# another python3 first on the PATH may not see.
set(TESSERA_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH
  "the Python with Debian's python3-grpcio and python3-protobuf (deploy/install-deps.sh)")
add_test(NAME api_grpc_client
  COMMAND ${TESSERA_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/grpc_client_test.py
    --bin-dir $<TARGET_FILE_DIR:tessera-server> --source-dir ${CMAKE_SOURCE_DIR}
    --work ${CMAKE_CURRENT_BINARY_DIR}/grpc_client)
add_test(NAME api_python_client
  COMMAND ${TESSERA_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
    --bin-dir $<TARGET_FILE_DIR:tessera-server> --source-dir ${CMAKE_SOURCE_DIR}
    --work ${CMAKE_CURRENT_BINARY_DIR}/python_client)
# connect-python's environment; without it, a Python that skips the test.
set(TESSERA_CONNECT_VENV /opt/tessera-connect CACHE PATH
  "the Python environment with connect-python that deploy/install-deps.sh makes")
if(EXISTS ${TESSERA_CONNECT_VENV}/bin/python)
  set(connect_python ${TESSERA_CONNECT_VENV}/bin/python)
else()
  set(connect_python ${Python3_EXECUTABLE})
endif()
add_test(NAME api_connect_client
  COMMAND ${connect_python} ${CMAKE_CURRENT_SOURCE_DIR}/connect_client_test.py
    --bin-dir $<TARGET_FILE_DIR:tessera-server> --source-dir ${CMAKE_SOURCE_DIR}
    --work ${CMAKE_CURRENT_BINARY_DIR}/connect_client)
set_tests_properties(api_schemathesis api_readme_examples api_buf_curl api_buf_lint
  api_grpc_client api_connect_client PROPERTIES LABELS api TIMEOUT 120)
# pip builds the package first.
set_tests_properties(api_python_client PROPERTIES LABELS api TIMEOUT 600)
set_tests_properties(api_buf_curl api_buf_lint api_grpc_client api_python_client
  api_connect_client PROPERTIES SKIP_RETURN_CODE 77)
