# p3_bag_import on ROS 1 bags written by python3-rosbag and a ROS 2 MCAP written by @mcap/core
# (both made in the test), through the pipeline. Domains 163, 164.
if(NOT TARGET p3_bag_import OR NOT P3_PARTS STREQUAL "all")
  return()
endif()
p3_script_test(test_bag_import COMMAND ${CMAKE_SOURCE_DIR}/tests/ros2_bag_import/test_import.sh
               LABELS replay interop lidar gnss dds TIMEOUT 300)
set_tests_properties(test_bag_import PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
