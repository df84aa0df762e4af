# Issue 13 item 8: the graph across three network namespaces (launch_scripts/netns_graph.sh),
# multicast discovery, a Fast DDS Discovery Server, multicast with DDS-Security. DDS domains
# 196-198 (inside namespaces of its own, so they meet no other traffic). Needs root: exit 77
# (SKIP) otherwise.
if(NOT P3_WITH_DDS OR NOT TARGET p3_sim_source OR NOT TARGET p3_record OR NOT TARGET p3_mcap_export
   OR NOT TARGET p3_lidar_slam_node OR NOT TARGET p3_gnss_node OR NOT TARGET p3_fusion_node)
  return()
endif()
p3_script_test(test_netns_graph COMMAND ${CMAKE_SOURCE_DIR}/tests/netns/test_netns_graph.sh
               LABELS dds security TIMEOUT 300)
# Serial: seven processes and real-time sweeps; the lost-cloud counts must not depend on what
# other tests load the cores with.
set_tests_properties(test_netns_graph PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
