# p3_component: the DDS base of every node (participant from a QoS profile, typed writers and
# readers with counters, ComponentStatus, shutdown, command line, logging, conversions).
find_package(yaml-cpp REQUIRED)  # --config FILE (cli.cpp)
find_package(tinyxml2 REQUIRED)  # QoS XML value checks (qos_check.cpp), as Fast DDS itself
# OpenSSL: the DDS-Security files are checked before a participant is created (security.cpp).
find_package(OpenSSL REQUIRED)
p3_library(p3_component
  SOURCES src/log.cpp src/cli.cpp src/shutdown.cpp src/participant.cpp src/pubsub.cpp
          src/status.cpp src/convert.cpp src/topics.cpp src/pacing.cpp src/follow.cpp
          src/guarded_type.cpp src/qos_check.cpp src/security.cpp src/spdp_serial.cpp
  DEPS p3_msgs p3_core Eigen3::Eigen Threads::Threads yaml-cpp tinyxml2::tinyxml2
       OpenSSL::Crypto)
# Fallback location of qos/ when the executable is not inside the source tree.
target_compile_definitions(p3_component PRIVATE P3_SOURCE_QOS_DIR="${CMAKE_SOURCE_DIR}/qos")

# Helpers shared by the DDS tests and the benchmark: deterministic messages, child processes.
p3_library(p3_component_testing
  SOURCES testing/src/sample_gen.cpp testing/src/child_process.cpp testing/src/raw_bytes.cpp
  DEPS p3_component)
target_include_directories(p3_component_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/testing/include)

# Checks a PKI folder (launch_scripts/make_pki.sh) for one identity and says what is wrong.
p3_executable(p3_security_check SOURCES src/security_check_main.cpp DEPS p3_component)

