# The documentation as a tested artifact: scripts/doc-examples.py runs every shell and Python
# example of README.md and docs/*.md against a kinematics-server it starts on a free loopback
# port and compares their output with the doc's. The Node.js examples need clients/node's npm
# dependencies: scripts/node-test.sh (a CI stage) runs them after `npm ci`.
add_test(NAME docs.examples
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/doc-examples.py
          --build=${CMAKE_BINARY_DIR} --only=sh,python
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.examples PROPERTIES
  LABELS docs TIMEOUT 300 SKIP_RETURN_CODE 77)
