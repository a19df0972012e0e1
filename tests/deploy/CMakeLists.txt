# SPDX-License-Identifier: Apache-2.0
# Deployment checks (docs/deployment.md): the container's build stage run on the host, the Dockerfile and
# Compose lint, the Kubernetes manifests validated offline, and the three-replica scale-out test. The lint
# and manifest checks need tests/deploy/tools.sh --install (npm) and kubectl; without them they are skipped.
set(DEPLOY_TESTS ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME deploy_docker_build_stage
  COMMAND bash ${DEPLOY_TESTS}/docker_build_stage_test.sh ${CMAKE_BINARY_DIR})
add_test(NAME deploy_docker_lint
  COMMAND bash ${DEPLOY_TESTS}/docker_lint_test.sh $<TARGET_FILE:meshadapt-server> $<TARGET_FILE:meshadapt-load>)
add_test(NAME deploy_k8s_validate
  COMMAND bash ${DEPLOY_TESTS}/k8s_validate_test.sh $<TARGET_FILE:meshadapt-server>)
add_test(NAME deploy_scale_out
  COMMAND bash ${DEPLOY_TESTS}/scale_out_test.sh $<TARGET_FILE_DIR:meshadapt-server>)
set_tests_properties(deploy_docker_lint deploy_k8s_validate PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
# The build stage reuses this build tree (cmake --build of three targets that are already built).
set_tests_properties(deploy_docker_build_stage PROPERTIES TIMEOUT 300 RESOURCE_LOCK build_tree)
# Alone, so the drain's timing is not at the mercy of a parallel test's CPU use.
set_tests_properties(deploy_scale_out PROPERTIES TIMEOUT 90 RUN_SERIAL TRUE)
