# SPDX-License-Identifier: Apache-2.0
# The Python and Node.js clients and buf curl against a real meshadapt-server (127.0.0.1:0), each checked
# against the C++ client (`meshadapt coarsen --server`). A missing interpreter or tool is a skip (77).
set(CLIENT_TEST_ENV
  MESHADAPT_SERVER_BIN=$<TARGET_FILE:meshadapt-server>
  MESHADAPT_CLI=$<TARGET_FILE:meshadapt>
  MESHADAPT_PYTHON_STUBS=${MESHADAPT_PYTHON_STUBS_DIR})

# Debian's interpreter, where python3-grpcio and friends live (not whatever python3 is first on PATH).
if(TARGET python_client_stubs AND EXISTS /usr/bin/python3)
  add_test(NAME python_client_tests
    COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/clients/python/tests -v)
  set_tests_properties(python_client_tests PROPERTIES ENVIRONMENT "${CLIENT_TEST_ENV}" TIMEOUT 300)
endif()

add_test(NAME node_client_tests COMMAND bash ${PROJECT_SOURCE_DIR}/clients/node/run-tests.sh)
set_tests_properties(node_client_tests PROPERTIES ENVIRONMENT "${CLIENT_TEST_ENV}" SKIP_RETURN_CODE 77 TIMEOUT 300)

add_test(NAME buf_curl_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/buf_curl_test.sh)
set_tests_properties(buf_curl_test PROPERTIES ENVIRONMENT "${CLIENT_TEST_ENV}" SKIP_RETURN_CODE 77 TIMEOUT 300)
