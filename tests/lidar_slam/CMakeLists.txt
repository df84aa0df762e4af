# Tests of p3_lidar_slam. sim_scene.* is a small ray-caster used by the synthetic tests.
add_library(p3_lidar_test_scene STATIC sim_scene.cpp)
target_link_libraries(p3_lidar_test_scene PUBLIC p3_lidar_slam)
p3_warnings(p3_lidar_test_scene)

p3_gtest(test_lidar_covariance SOURCES test_covariance.cpp DEPS p3_lidar_slam
  LABELS unit lidar TIMEOUT 60)
p3_gtest(test_lidar_pose_graph SOURCES test_pose_graph.cpp DEPS p3_lidar_slam
  LABELS unit lidar TIMEOUT 60)
p3_gtest(test_lidar_loop_closure SOURCES test_loop_closure.cpp DEPS p3_lidar_test_scene
  LABELS unit lidar TIMEOUT 60)
p3_gtest(test_lidar_montecarlo SOURCES test_montecarlo.cpp DEPS p3_lidar_test_scene
  LABELS unit lidar TIMEOUT 180)
p3_gtest(test_lidar_odometry SOURCES test_odometry.cpp DEPS p3_lidar_test_scene
  LABELS unit lidar TIMEOUT 120)
p3_gtest(test_lidar_dynamic_filter SOURCES test_dynamic_filter.cpp DEPS p3_lidar_test_scene
  LABELS unit lidar TIMEOUT 60)
p3_gtest(test_lidar_io SOURCES test_io.cpp DEPS p3_lidar_slam LABELS unit lidar TIMEOUT 60)
p3_gtest(test_lidar_realdata SOURCES test_realdata.cpp DEPS p3_lidar_slam
  LABELS unit lidar realdata TIMEOUT 120)
# Drift on the simulator's urban-canyon-small scene (runs $P3_BIN_DIR/p3_sim, needs the sim part).
if(P3_PARTS STREQUAL "all" OR "sim" IN_LIST P3_PARTS)
  p3_gtest(test_lidar_sim_drift SOURCES test_sim_drift.cpp DEPS p3_lidar_slam
    LABELS lidar sim TIMEOUT 180)
  add_dependencies(test_lidar_sim_drift p3_sim_cli)  # defined later (tools/sim)
  p3_gtest(test_lidar_sim_loop SOURCES test_sim_loop.cpp DEPS p3_lidar_slam
    LABELS lidar sim TIMEOUT 240)
  add_dependencies(test_lidar_sim_loop p3_sim_cli)
  p3_gtest(test_lidar_sim_corner SOURCES test_sim_corner.cpp DEPS p3_lidar_slam
    LABELS lidar sim TIMEOUT 120)
  add_dependencies(test_lidar_sim_corner p3_sim_cli)
  # Issue 12: open park, stop with traffic, one-sided street (20 s each, other seeds).
  # Sanitized, its 6 simulated runs take more than 10x (over 900 s).
  p3_gtest(test_lidar_sim_dynamic SOURCES test_sim_dynamic.cpp DEPS p3_lidar_slam
    LABELS lidar sim TIMEOUT 300 SANITIZED_TIMEOUT 2400)
  add_dependencies(test_lidar_sim_dynamic p3_sim_cli)
  # Session 6: the calibrated relative covariance on a held-out seed (in-band share).
  p3_gtest(test_lidar_sim_relcov SOURCES test_sim_relcov.cpp DEPS p3_lidar_slam
    LABELS lidar sim TIMEOUT 180)
  add_dependencies(test_lidar_sim_relcov p3_sim_cli)
  # p3_lidar_odom: unreadable scans skipped and counted, --strict stops.
  p3_gtest(test_lidar_odom_cli SOURCES test_odom_cli.cpp DEPS p3_lidar_slam
    LABELS lidar sim TIMEOUT 120)
  add_dependencies(test_lidar_odom_cli p3_sim_cli p3_lidar_odom)
endif()
# Front-end dump (exact hex floats) and per-stage medians, to compare two builds byte for byte.
p3_executable(lidar_front_dump SOURCES front_dump.cpp DEPS p3_lidar_slam)
p3_gtest(test_lidar_front_equivalence SOURCES test_front_equivalence.cpp DEPS p3_lidar_slam
  LABELS unit lidar TIMEOUT 60)
# KdTree3f vs nanoflann and VoxelMap vs the former map (exact equivalence).
p3_gtest(test_lidar_kdtree_map SOURCES test_kdtree_map.cpp DEPS p3_lidar_slam
  LABELS unit lidar TIMEOUT 60)
