// Unit tests of p3_component without network traffic: command line, logging levels, QoS file
// lookup and consistency, stage timers, message conversions, topic table.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include "p3/dds/cli.h"
#include "p3/dds/convert.h"
#include "p3/dds/participant.h"
#include "p3/dds/qos_check.h"
#include "p3/dds/spdp_serial.h"
#include "p3/dds/status.h"
#include "p3/dds/testing/child_process.h"
#include "p3/dds/testing/sample_gen.h"
#include "p3/dds/topics.h"

namespace msg = p3loam::msg;

namespace {
std::optional<int> ParseArgs(p3::dds::CommandLine& cli, std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return cli.Parse(static_cast<int>(argv.size()), argv.data());
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(CommandLine, CommonAndNodeOptions) {
  p3::dds::CommandLine cli("p3_test", "test");
  double rate = 1.5;
  bool flag = false;
  std::string name = "x";
  cli.AddOption("rate", "rate", &rate);
  cli.AddFlag("fast", "fast", &flag);
  cli.AddOption("name", "name", &name);
  const std::string config = ::testing::TempDir() + "/p3_cli_common.yaml";
  std::ofstream(config) << "# empty mapping\n";
  auto rc = ParseArgs(cli, {"p3_test", "--domain", "17", "--qos=/tmp/q.xml", "--config", config,
                            "--log-level", "warn", "--rate", "2.5", "--fast", "--name=y"});
  EXPECT_FALSE(rc.has_value());
  EXPECT_EQ(cli.node().domain, 17);
  EXPECT_EQ(cli.node().qos_file, "/tmp/q.xml");
  EXPECT_EQ(cli.node().config_file, config);
  EXPECT_EQ(cli.node().log_level, p3::dds::LogLevel::kWarn);
  EXPECT_DOUBLE_EQ(rate, 2.5);
  EXPECT_TRUE(flag);
  EXPECT_EQ(name, "y");
  EXPECT_NE(cli.Usage().find("--domain"), std::string::npos);
  p3::dds::SetLogLevel(p3::dds::LogLevel::kInfo);
}

// --config FILE sets every option of the program; the command line overrides it.
TEST(CommandLine, ConfigFileSetsOptions) {
  const std::string path = ::testing::TempDir() + "/p3_cli_config.yaml";
  std::ofstream(path) << "domain: 21\nrate: 7.25\nfast: true\nname: from_file\n"
                         "topics: [p3/gnss/raw, p3/lidar/points]\nlog-level: error\n";
  p3::dds::CommandLine cli("p3_test", "test");
  double rate = 1.5;
  bool flag = false;
  std::string name = "x", topics;
  cli.AddOption("rate", "rate", &rate);
  cli.AddFlag("fast", "fast", &flag);
  cli.AddOption("name", "name", &name);
  cli.AddOption("topics", "topics", &topics);
  EXPECT_FALSE(ParseArgs(cli, {"p3_test", "--config", path, "--name", "cli"}).has_value());
  EXPECT_EQ(cli.node().domain, 21);
  EXPECT_DOUBLE_EQ(rate, 7.25);
  EXPECT_TRUE(flag);
  EXPECT_EQ(name, "cli");  // the command line wins
  EXPECT_EQ(topics, "p3/gnss/raw,p3/lidar/points");
  EXPECT_EQ(cli.node().log_level, p3::dds::LogLevel::kError);
  p3::dds::SetLogLevel(p3::dds::LogLevel::kInfo);
}

TEST(CommandLine, ConfigFileErrorsNameFileLineAndKey) {
  auto run = [](const std::string& text, std::string* err) {
    const std::string path = ::testing::TempDir() + "/p3_cli_bad.yaml";
    std::ofstream(path) << text;
    p3::dds::CommandLine cli("p3_test", "test");
    double rate = 1;
    bool flag = false;
    cli.AddOption("rate", "rate", &rate);
    cli.AddFlag("fast", "fast", &flag);
    ::testing::internal::CaptureStderr();
    auto rc = ParseArgs(cli, {"p3_test", "--config=" + path});
    *err = ::testing::internal::GetCapturedStderr();
    return rc;
  };
  std::string err;
  EXPECT_EQ(run("rate: 2\nrat: 3\n", &err), 2);
  EXPECT_NE(err.find("p3_cli_bad.yaml:2: unknown key 'rat'"), std::string::npos) << err;
  EXPECT_EQ(run("rate: fast\n", &err), 2);
  EXPECT_NE(err.find(":1: bad value 'fast' for 'rate'"), std::string::npos) << err;
  EXPECT_EQ(run("fast: maybe\n", &err), 2);
  EXPECT_NE(err.find("'fast' is a flag: true or false"), std::string::npos) << err;
  EXPECT_EQ(run("rate: [1, 2\n", &err), 2);  // YAML syntax error, with its line
  EXPECT_NE(err.find("config "), std::string::npos) << err;
  EXPECT_EQ(run("- rate\n", &err), 2);
  EXPECT_NE(err.find("expected a mapping"), std::string::npos) << err;
  p3::dds::CommandLine cli("p3_test", "test");
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(ParseArgs(cli, {"p3_test", "--config", "/nonexistent/c.yaml"}), 2);
  err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("cannot read config file /nonexistent/c.yaml"), std::string::npos) << err;
}

TEST(CommandLine, Errors) {
  {
    p3::dds::CommandLine cli("p3_test", "test");
    EXPECT_EQ(ParseArgs(cli, {"p3_test", "--bogus"}), 2);
  }
  {
    p3::dds::CommandLine cli("p3_test", "test");
    EXPECT_EQ(ParseArgs(cli, {"p3_test", "--domain", "abc"}), 2);
  }
  {
    p3::dds::CommandLine cli("p3_test", "test");
    EXPECT_EQ(ParseArgs(cli, {"p3_test", "--domain"}), 2);
  }
  {
    p3::dds::CommandLine cli("p3_test", "test");
    EXPECT_EQ(ParseArgs(cli, {"p3_test", "--log-level", "loud"}), 2);
  }
  {
    p3::dds::CommandLine cli("p3_test", "test");
    testing::internal::CaptureStdout();
    EXPECT_EQ(ParseArgs(cli, {"p3_test", "--help"}), 0);
    EXPECT_NE(testing::internal::GetCapturedStdout().find("Usage: p3_test"), std::string::npos);
  }
}

TEST(QosFiles, ResolveOrder) {
  std::string loop = p3::dds::testing::QosPath("fastdds_profiles_loopback.xml");
  EXPECT_EQ(p3::dds::ResolveQosFile(loop), loop);
  EXPECT_THROW(p3::dds::ResolveQosFile("/nonexistent/q.xml"), std::runtime_error);
  setenv("P3_QOS_FILE", loop.c_str(), 1);
  EXPECT_EQ(p3::dds::ResolveQosFile(""), loop);
  unsetenv("P3_QOS_FILE");
  std::string def = p3::dds::ResolveQosFile("");
  EXPECT_NE(def.find("fastdds_profiles.xml"), std::string::npos);
}

TEST(QosFiles, LoopbackVariantHasTheSameEndpointProfiles) {
  auto endpoints = [](const std::string& text) {
    size_t a = text.find("<!-- ===== Endpoint profiles");
    size_t b = text.find("</profiles>");
    return a == std::string::npos || b == std::string::npos ? std::string() : text.substr(a, b - a);
  };
  std::string full = ReadFile(p3::dds::testing::QosPath("fastdds_profiles.xml"));
  std::string loop = ReadFile(p3::dds::testing::QosPath("fastdds_profiles_loopback.xml"));
  ASSERT_FALSE(endpoints(full).empty());
  EXPECT_EQ(endpoints(full), endpoints(loop));
  EXPECT_NE(loop.find("<address>127.0.0.1</address>"), std::string::npos);
  std::string cyclone = ReadFile(p3::dds::testing::QosPath("cyclone_loopback.xml"));
  EXPECT_NE(cyclone.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
}

TEST(QosFiles, FastDdsLoadsEveryProfile) {
  namespace fdds = eprosima::fastdds::dds;
  auto* f = fdds::DomainParticipantFactory::get_instance();
  for (const char* file : {"fastdds_profiles.xml", "fastdds_profiles_loopback.xml"}) {
    ASSERT_EQ(f->load_XML_profiles_file(p3::dds::testing::QosPath(file)), ReturnCode_t::RETCODE_OK)
        << file;
  }
  fdds::DomainParticipantQos qos;
  for (const char* p : {"participant", "participant_udp", "participant_shm"}) {
    EXPECT_EQ(f->get_participant_qos_from_profile(p, qos), ReturnCode_t::RETCODE_OK) << p;
  }
  // Every profile named in the topic table exists (checked on a real publisher in dds tests).
  for (const auto& t : p3::dds::ProjectTopics()) {
    EXPECT_TRUE(t.profile == "sensor_cloud" || t.profile == "gnss_epoch" ||
                t.profile == "latched_state" || t.profile == "output" || t.profile == "status")
        << t.name;
  }
}

TEST(StageTimer, MedianMaxAndWindow) {
  p3::dds::StageTimer t("odometry");
  for (double ms : {5.0, 1.0, 3.0, 10.0}) t.Add(ms);
  auto s = t.Snapshot(true);
  EXPECT_EQ(s.name(), "odometry");
  EXPECT_DOUBLE_EQ(s.median_ms(), 4.0);
  EXPECT_DOUBLE_EQ(s.max_ms(), 10.0);
  EXPECT_DOUBLE_EQ(s.last_ms(), 10.0);
  EXPECT_DOUBLE_EQ(s.total_ms(), 19.0);
  EXPECT_EQ(s.count(), 4u);
  t.Add(2.0);
  s = t.Snapshot(false);
  EXPECT_DOUBLE_EQ(s.median_ms(), 2.0);  // new window
  EXPECT_DOUBLE_EQ(s.max_ms(), 2.0);
  EXPECT_EQ(s.count(), 5u);
  { auto scope = t.Measure(); }
  EXPECT_EQ(t.Snapshot(false).count(), 6u);
  EXPECT_DOUBLE_EQ(p3::dds::Median({}), 0.0);
  EXPECT_DOUBLE_EQ(p3::dds::Median({3, 1, 2}), 2.0);
}

TEST(Convert, GpsTime) {
  p3::core::GpsTime t;
  t.sec = 1300000123;
  t.frac_s = 0.25;
  msg::Time m = p3::dds::ToMsg(t);
  EXPECT_EQ(m.sec(), 1300000123);
  EXPECT_EQ(m.nanosec(), 250000000u);
  EXPECT_TRUE(p3::dds::FromMsg(m) == t);
  t.frac_s = 0.9999999999;  // rounds up to the next second
  m = p3::dds::ToMsg(t);
  EXPECT_EQ(m.sec(), 1300000124);
  EXPECT_EQ(m.nanosec(), 0u);
  // Wall clock in GPST: after 2020 and GPST = UTC + 18 s.
  EXPECT_GT(p3::dds::WallClockGpst().sec, 1261872018);
}

TEST(Convert, PointCloudBlockCopy) {
  p3::dds::PlainCloud c;
  c.stamp.sec = 1300000000;
  c.stamp.frac_s = 0.5;
  c.seq = 9;
  c.ring_count = 16;
  c.scan_period_s = 0.1f;
  for (int i = 0; i < 1000; ++i) {
    c.points.push_back({float(i), float(-i), 0.5f * i, float(i % 256), float(i % 16), 1e-4f * i});
  }
  msg::PointCloud m;
  p3::dds::ToMsg(c, &m);
  EXPECT_EQ(m.width(), 1000u);
  EXPECT_EQ(m.height(), 1u);
  EXPECT_EQ(m.point_step(), 24u);
  EXPECT_EQ(m.row_step(), 24000u);
  EXPECT_EQ(m.fields().size(), 6u);
  EXPECT_EQ(m.fields()[5].name(), "time");
  EXPECT_EQ(m.fields()[5].offset(), 20u);
  p3::dds::PlainCloud back;
  std::string err;
  ASSERT_TRUE(p3::dds::FromMsg(m, &back, &err)) << err;
  ASSERT_EQ(back.points.size(), 1000u);
  EXPECT_EQ(std::memcmp(back.points.data(), c.points.data(), 24000), 0);
  EXPECT_EQ(back.seq, 9u);
  EXPECT_EQ(back.ring_count, 16);
  EXPECT_TRUE(back.stamp == c.stamp);
}

TEST(Convert, PointCloudOtherLayout) {
  // A PCL PointXYZIR-like layout: x y z float32, intensity uint8, ring uint16, no time.
  msg::PointCloud m;
  m.height(2);
  m.width(2);
  m.point_step(16);
  m.row_step(32);
  auto field = [](const char* n, uint32_t off, uint8_t t) {
    msg::PointField f;
    f.name(n);
    f.offset(off);
    f.datatype(t);
    f.count(1);
    return f;
  };
  m.fields() = {field("x", 0, msg::POINT_FLOAT32), field("y", 4, msg::POINT_FLOAT32),
                field("z", 8, msg::POINT_FLOAT32), field("intensity", 12, msg::POINT_UINT8),
                field("ring", 14, msg::POINT_UINT16)};
  m.data().assign(64, 0);
  for (int i = 0; i < 4; ++i) {
    float xyz[3] = {1.f + i, 2.f + i, 3.f + i};
    uint16_t ring = static_cast<uint16_t>(100 + i);
    std::memcpy(&m.data()[16 * i], xyz, 12);
    m.data()[16 * i + 12] = static_cast<uint8_t>(200 + i);
    std::memcpy(&m.data()[16 * i + 14], &ring, 2);
  }
  p3::dds::PlainCloud c;
  std::string err;
  ASSERT_TRUE(p3::dds::FromMsg(m, &c, &err)) << err;
  ASSERT_EQ(c.points.size(), 4u);
  EXPECT_FLOAT_EQ(c.points[3].x, 4.f);
  EXPECT_FLOAT_EQ(c.points[3].z, 6.f);
  EXPECT_FLOAT_EQ(c.points[3].intensity, 203.f);
  EXPECT_FLOAT_EQ(c.points[3].ring, 103.f);
  EXPECT_FLOAT_EQ(c.points[3].time, 0.f);
  // Errors: missing z, short data, big-endian.
  auto no_z = m;
  no_z.fields().erase(no_z.fields().begin() + 2);
  EXPECT_FALSE(p3::dds::FromMsg(no_z, &c, &err));
  EXPECT_NE(err.find("no field z"), std::string::npos);
  auto short_data = m;
  short_data.data().resize(40);
  EXPECT_FALSE(p3::dds::FromMsg(short_data, &c, &err));
  auto be = m;
  be.is_bigendian(true);
  EXPECT_FALSE(p3::dds::FromMsg(be, &c, &err));
}

TEST(Convert, PoseAndTransform) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(1.5, -2.5, 3.25);
  p3::dds::Matrix6d cov;
  for (int i = 0; i < 36; ++i) cov(i / 6, i % 6) = i;
  msg::PoseWithCov m;
  p3::dds::ToMsg(T, cov, &m);
  EXPECT_DOUBLE_EQ(m.covariance()[6 * 2 + 3], cov(2, 3));  // row-major
  Eigen::Isometry3d back = p3::dds::PoseFromMsg(m);
  EXPECT_LT((back.matrix() - T.matrix()).norm(), 1e-12);
  EXPECT_EQ(p3::dds::CovarianceFromMsg(m), cov);
  msg::Transform tm;
  p3::dds::ToMsg(T, &tm);
  double qn = 0;
  for (double q : tm.rotation_xyzw()) qn += q * q;
  EXPECT_NEAR(qn, 1.0, 1e-15);
  EXPECT_LT((p3::dds::FromMsg(tm).matrix() - T.matrix()).norm(), 1e-12);
}

TEST(Topics, TableMatchesDevelopingMd) {
  std::string dev =
      ReadFile(std::string(std::getenv("P3_SOURCE_DIR") ? std::getenv("P3_SOURCE_DIR") : ".") +
               "/docs/DEVELOPING.md");
  ASSERT_FALSE(dev.empty());
  for (const auto& t : p3::dds::ProjectTopics()) {
    std::string row = "| `" + t.name + "` | " + t.type;
    EXPECT_NE(dev.find(row), std::string::npos) << row;
    EXPECT_NE(dev.find("`" + t.profile + "`"), std::string::npos);
  }
  EXPECT_EQ(p3::dds::FindTopic("p3/nope"), nullptr);
  EXPECT_EQ(p3::dds::DdsTypeName(*p3::dds::FindTopic("p3/gnss/raw")), "p3loam::msg::GnssRaw");
}

// QoS XML values are checked before Fast DDS loads the file (it accepts a negative depth).
TEST(QosFiles, ProjectFilesPassTheValueChecks) {
  for (const char* f : {"fastdds_profiles.xml", "fastdds_profiles_loopback.xml"}) {
    EXPECT_NO_THROW(p3::dds::ValidateQosXml(p3::dds::testing::QosPath(f))) << f;
  }
}

TEST(QosFiles, BadValuesRejectedNamingFileLineAndElement) {
  const std::string src = ReadFile(p3::dds::testing::QosPath("fastdds_profiles_loopback.xml"));
  // The first <tag>value</tag> of the file with another value.
  auto with = [&](const std::string& tag, const std::string& value) {
    std::string text = src;
    const size_t at = text.find("<" + tag + ">");
    if (at == std::string::npos) return text;
    const size_t from = at + tag.size() + 2;
    text.replace(from, text.find('<', from) - from, value);
    return text;
  };
  auto check = [&](const std::string& text) {
    const std::string path = ::testing::TempDir() + "/bad_qos.xml";
    std::ofstream(path) << text;
    try {
      p3::dds::ValidateQosXml(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(check(with("depth", "4")), "accepted");
  std::string err = check(with("depth", "-4"));
  EXPECT_NE(err.find("bad_qos.xml:"), std::string::npos) << err;
  EXPECT_NE(err.find("<depth> ("), std::string::npos) << err;
  EXPECT_NE(err.find("must be an integer in [1, 2147483647], got '-4'"), std::string::npos) << err;
  EXPECT_NE(err.find("(data_writer 'sensor_cloud' > topic > historyQos > depth)"),
            std::string::npos)
      << err;  // the path names the profile
  err = check(with("nanosec", "1000000000"));
  EXPECT_NE(err.find("<nanosec>"), std::string::npos) << err;
  err = check(with("max_samples", "-7"));
  EXPECT_NE(err.find("or -1 (unlimited), got '-7'"), std::string::npos) << err;
  err = check(with("sec", "soon"));
  EXPECT_NE(err.find("got 'soon'"), std::string::npos) << err;
  std::string broken = src;
  broken.erase(broken.find("</profiles>"));
  err = check(broken);
  EXPECT_NE(err.find("not well-formed XML"), std::string::npos) << err;
  // A participant refuses such a file with the same message.
  const std::string text = with("depth", "-4");
  const std::string path = ::testing::TempDir() + "/bad_qos_participant.xml";
  std::ofstream(path) << text;
  p3::dds::NodeOptions o = p3::dds::testing::LoopbackNode(109, "bad_qos");
  o.qos_file = path;
  try {
    p3::dds::Participant p(o);
    ADD_FAILURE() << "accepted " << path;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad_qos_participant.xml:"), std::string::npos)
        << e.what();
  }
}

namespace {
// An RTPS message: header, INFO_TS, then a DATA of writer `writer` (little endian).
std::vector<uint8_t> RtpsWithData(uint32_t writer, uint8_t first_submessage = 0x09) {
  std::vector<uint8_t> m = {'R', 'T', 'P', 'S', 2, 3, 1, 15};
  m.resize(20, 0xab);                                 // GUID prefix
  m.insert(m.end(), {first_submessage, 0x01, 8, 0});  // INFO_TS (or another), 8 bytes
  m.resize(m.size() + 8, 0);
  m.insert(m.end(), {0x15, 0x05, 24, 0, 0, 0, 16, 0});  // DATA, octetsToInlineQos 16
  m.insert(m.end(), {0, 1, 0, 0xc7});                   // readerId
  m.insert(m.end(),
           {uint8_t(writer >> 24), uint8_t(writer >> 16), uint8_t(writer >> 8), uint8_t(writer)});
  m.resize(m.size() + 12, 0);  // sequence number, 4 bytes of payload
  return m;
}
}  // namespace

TEST(SpdpSerial, FindsTheSpdpWriterData) {
  const auto spdp = RtpsWithData(0x000100c2);
  EXPECT_TRUE(p3::dds::HasSpdpData(spdp.data(), spdp.size()));
  const auto sedp = RtpsWithData(0x000003c2);  // SEDP publications writer
  EXPECT_FALSE(p3::dds::HasSpdpData(sedp.data(), sedp.size()));
  const auto secured = RtpsWithData(0x000100c2, 0x33);  // behind an SRTPS_PREFIX
  EXPECT_FALSE(p3::dds::HasSpdpData(secured.data(), secured.size()));
  for (size_t n : {size_t{0}, size_t{19}, size_t{40}}) {  // truncated: no read past the end
    EXPECT_FALSE(p3::dds::HasSpdpData(spdp.data(), n)) << n;
  }
  auto not_rtps = spdp;
  not_rtps[0] = 'X';
  EXPECT_FALSE(p3::dds::HasSpdpData(not_rtps.data(), not_rtps.size()));
}

TEST(SpdpSerial, WrapsUdpOnceDropsShmAndTheParticipantWorks) {
  namespace fdds = eprosima::fastdds::dds;
  namespace frtps = eprosima::fastdds::rtps;
  fdds::DomainParticipantQos qos;
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.push_back(std::make_shared<frtps::UDPv4TransportDescriptor>());
  qos.transport().user_transports.push_back(
      std::make_shared<frtps::SharedMemTransportDescriptor>());
  int shm_removed = 0;
  EXPECT_EQ(p3::dds::SerializeSpdpReception(&qos, &shm_removed), 1);
  EXPECT_EQ(shm_removed, 1);
  EXPECT_EQ(p3::dds::SerializeSpdpReception(&qos, &shm_removed), 0);  // already wrapped
  EXPECT_EQ(shm_removed, 0);
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  // Still recognised by kind.
  EXPECT_NE(
      dynamic_cast<frtps::UDPv4TransportDescriptor*>(qos.transport().user_transports[0].get()),
      nullptr);
  // Two participants of this process on the wrapped transports discover each other (their SPDP
  // goes through the wrapper: the count grows).
  auto* f = fdds::DomainParticipantFactory::get_instance();
  const uint64_t before = p3::dds::SpdpSerializedCount();
  qos.transport().user_transports.resize(1);  // UDP only, on lo, discovery by unicast
  auto udp = std::dynamic_pointer_cast<frtps::UDPv4TransportDescriptor>(
      qos.transport().user_transports[0]);
  ASSERT_NE(udp, nullptr);
  udp->interfaceWhiteList.push_back("127.0.0.1");
  eprosima::fastrtps::rtps::Locator_t peer;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
  qos.wire_protocol().builtin.initialPeersList.push_back(peer);
  qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod = {0, 100000000};
  fdds::DomainParticipant* a = f->create_participant(118, qos);
  fdds::DomainParticipant* b = f->create_participant(118, qos);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  for (int i = 0; i < 50 && p3::dds::SpdpSerializedCount() == before; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_GT(p3::dds::SpdpSerializedCount(), before);
  f->delete_participant(b);
  f->delete_participant(a);
}
