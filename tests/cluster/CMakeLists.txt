# The cluster topology: the multi-host test in network namespaces (label
# cluster) and the offline checks of deploy/docker-compose.yml and
# deploy/kubernetes/ against it (label deploy). Python drivers: Debian's
# interpreter, which has the python3-yaml that deploy/install-deps.sh installs.
find_program(TESSERA_CLUSTER_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(cluster_dir ${CMAKE_CURRENT_SOURCE_DIR})

if(TARGET tessera-server AND TARGET tessera-worker AND TARGET tessera)
  add_test(NAME cluster_netns
    COMMAND ${TESSERA_CLUSTER_PYTHON} ${cluster_dir}/netns_cluster_test.py
      --bin $<TARGET_FILE_DIR:tessera-server> --source ${CMAKE_SOURCE_DIR}
      --work ${CMAKE_CURRENT_BINARY_DIR}/netns)
  # Five render processes on two cores: alone, so that heartbeats are not
  # starved by other tests.
  set_tests_properties(cluster_netns PROPERTIES LABELS cluster TIMEOUT 600 PROCESSORS 2
    ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endif()

# Chaos on the same kind of cluster (label chaos): seeded faults of workers,
# links and the server under three applications' sessions. Alone, as the
# cluster test: its bounds are times from a fault to the next frame.
if(TARGET tessera-server AND TARGET tessera-worker)
  add_test(NAME cluster_netns_chaos
    COMMAND ${TESSERA_CLUSTER_PYTHON} ${cluster_dir}/netns_chaos_test.py
      --bin $<TARGET_FILE_DIR:tessera-server> --source ${CMAKE_SOURCE_DIR}
      --work ${CMAKE_CURRENT_BINARY_DIR}/netns-chaos)
  set_tests_properties(cluster_netns_chaos PROPERTIES LABELS chaos TIMEOUT 600 PROCESSORS 2
    ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endif()

# The compose cluster for real (label compose): a private dockerd under
# /var/cache/tessera/docker builds the images from these executables and runs
# the compose file. Alone, as the cluster test: image builds and four
# containers load both cores. 77: the kernel will not run dockerd.
if(TARGET tessera-server AND TARGET tessera-worker AND TARGET tessera)
  add_test(NAME cluster_compose
    COMMAND ${TESSERA_CLUSTER_PYTHON} ${cluster_dir}/compose_cluster_test.py
      --bin $<TARGET_FILE_DIR:tessera-server> --source ${CMAKE_SOURCE_DIR}
      --work ${CMAKE_CURRENT_BINARY_DIR}/compose-cluster)
  set_tests_properties(cluster_compose PROPERTIES LABELS compose TIMEOUT 2700 RUN_SERIAL TRUE
    SKIP_RETURN_CODE 77 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endif()

add_test(NAME deploy_docker_compose
  COMMAND ${TESSERA_CLUSTER_PYTHON} ${cluster_dir}/docker_compose_test.py --source ${CMAKE_SOURCE_DIR}
    --work ${CMAKE_CURRENT_BINARY_DIR}/compose)
add_test(NAME deploy_kubernetes
  COMMAND ${TESSERA_CLUSTER_PYTHON} ${cluster_dir}/kubernetes_test.py --source ${CMAKE_SOURCE_DIR}
    --work ${CMAKE_CURRENT_BINARY_DIR}/kubernetes)
set_tests_properties(deploy_docker_compose deploy_kubernetes PROPERTIES LABELS deploy TIMEOUT 120
  ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
