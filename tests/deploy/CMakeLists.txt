# SPDX-License-Identifier: Apache-2.0
# Deployment: the health port, real nginx in front of real gkplan-server
# replicas on loopback, client-side round robin, and (deploy_manifests) the
# Dockerfile, compose file and Kubernetes manifests parsed and checked.
# `ctest -L deploy` selects them. No container runtime or cluster needed.
find_program(GKPLAN_NGINX nginx PATHS /usr/sbin /sbin)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

if(GKPLAN_NGINX)
  add_executable(deploy_test
    deploy_test.cc cluster.cc
    ${CMAKE_SOURCE_DIR}/tests/integration/server_process.cc
    ${CMAKE_SOURCE_DIR}/tests/integration/test_requests.cc)
  target_link_libraries(deploy_test PRIVATE
    gkplan_client gkplan_convert gkplan_std_grpc_stubs GTest::gtest_main gkplan_warnings)
  target_compile_definitions(deploy_test PRIVATE
    GKPLAN_SERVER_BIN="$<TARGET_FILE:gkplan-server>"
    GKPLAN_NGINX_BIN="${GKPLAN_NGINX}"
    GKPLAN_RENDER_NGINX="${CMAKE_SOURCE_DIR}/deploy/nginx/render-local.sh")
  add_dependencies(deploy_test gkplan-server)
  gtest_discover_tests(deploy_test
    DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS deploy TIMEOUT 120)
else()
  message(WARNING "nginx not found (deploy/install-deps.sh installs it): deploy_test skipped")
endif()

add_test(NAME deploy_manifests
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/manifests_test.py -v
    --bin-dir $<TARGET_FILE_DIR:gkplan-server>
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(deploy_manifests PROPERTIES LABELS deploy TIMEOUT 60)
