// p3_sim_source end to end: the executable publishes urban-canyon-small (5 s) with --max to
// in-test DDS readers (loopback QoS, domains 180..189). Counts, contents (point count and
// checksum of every sweep against the simulator library), GNSS epochs, ephemerides (also for
// a late-joining reader), truth, ComponentStatus, pacing with --rate, SIGINT (after the end
// and mid-run), bad input.
#include <gtest/gtest.h>
#include <p3msgs/gnssPubSubTypes.h>
#include <p3msgs/pointcloudPubSubTypes.h>
#include <p3msgs/simPubSubTypes.h>
#include <p3msgs/statusPubSubTypes.h>
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "p3/dds/convert.h"
#include "p3/dds/pubsub.h"
#include "p3/dds/testing/child_process.h"
#include "p3/gnss_msgs/convert.h"
#include "p3/sim/simulator.h"
#include "p3/sim_source/convert.h"

namespace {

namespace msg = p3loam::msg;
using p3::dds::Participant;
using p3::dds::Reader;
using p3::dds::SampleInfo;
using p3::dds::testing::BinPath;
using p3::dds::testing::ChildProcess;
using p3::dds::testing::LoopbackNode;
using p3::dds::testing::QosPath;
using Clock = std::chrono::steady_clock;

constexpr double kDuration = 5.0;

std::string ScenarioPath() {
  const char* src = std::getenv("P3_SOURCE_DIR");
  return std::string(src ? src : ".") + "/tools/sim/scenarios/urban-canyon-small.yaml";
}

bool NavDataPresent() {
  const char* d = std::getenv("P3_SHARED_DATA_DIR");
  return std::filesystem::exists(std::string(d ? d : "../shared/data") +
                                 "/gnss/urbannav-hk-tst-20190428/hksc1180.19n");
}

bool WaitUntil(const std::function<bool()>& done, double timeout_s) {
  const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (!done()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

// What the simulator library produces for the same scenario, step by step.
struct Reference {
  std::vector<uint64_t> scan_checksums;
  std::vector<size_t> scan_points;
  std::vector<p3::core::GpsTime> scan_stamps, epoch_times;
  std::vector<size_t> epoch_sats;
  size_t ephemerides = 0, truths = 0;
  std::map<std::string, int> last_iode;  // per satellite, the latest set sent
};

Reference Simulate() {
  // The first kDuration s of the FULL scenario, which --duration must reproduce (issue 13):
  // sweeps k / 10 Hz < 5 s, epochs j / 1 Hz <= 5 s.
  p3::sim::Scenario s = p3::sim::LoadScenario(ScenarioPath());
  p3::sim::Simulator sim(s);
  Reference r;
  p3::sim::Step st;
  while (sim.Next(&st)) {
    const double t = st.time - s.start;
    if (t > kDuration + 1e-6) break;
    if (t > kDuration - 1e-6 && !st.has_gnss) continue;
    if (t > kDuration - 1e-6) st.has_scan = false;
    ++r.truths;
    if (st.has_scan) {
      r.scan_checksums.push_back(p3::sim_source::ScanChecksum(st.scan));
      r.scan_points.push_back(st.scan.size());
      r.scan_stamps.push_back(st.scan.stamp);
    }
    if (st.has_gnss) {
      r.epoch_times.push_back(st.gnss.time);
      r.epoch_sats.push_back(st.gnss.sats.size());
      r.ephemerides += st.ephemerides.size();
      for (const auto& e : st.ephemerides) r.last_iode[e.sat.ToString()] = e.iode;
    }
  }
  return r;
}

// Everything the in-test readers received.
struct Received {
  std::mutex mutex;
  std::vector<uint64_t> cloud_seq, cloud_checksums;
  std::vector<size_t> cloud_points;
  std::vector<p3::core::GpsTime> cloud_stamps;
  std::vector<Clock::time_point> cloud_arrival;
  std::vector<uint16_t> ring_counts;
  std::vector<p3::core::GpsTime> epoch_times;
  std::vector<size_t> epoch_sats;
  std::vector<std::string> eph_sats;
  size_t truths = 0, truth_gnss = 0, truth_sats = 0;
  std::vector<std::string> errors;
};

struct Readers {
  Readers(Participant& p, Received* rx)
      : cloud(p, "p3/lidar/points", "sensor_cloud",
              [rx](const msg::PointCloud& m, const SampleInfo&) {
                p3::dds::PlainCloud c;
                std::string err;
                const bool ok = p3::dds::FromMsg(m, &c, &err);
                std::lock_guard<std::mutex> lock(rx->mutex);
                if (!ok) rx->errors.push_back(err);
                rx->cloud_seq.push_back(m.header().seq());
                rx->cloud_checksums.push_back(p3::sim_source::CloudChecksum(c));
                rx->cloud_points.push_back(c.points.size());
                rx->cloud_stamps.push_back(c.stamp);
                rx->cloud_arrival.push_back(Clock::now());
                rx->ring_counts.push_back(m.ring_count());
                return ok;
              }),
        raw(p, "p3/gnss/raw", "gnss_epoch",
            [rx](const msg::GnssRaw& m, const SampleInfo&) {
              p3::gnss::ObsEpoch e;
              std::string err;
              const bool ok = p3::gnss_msgs::FromMsg(m, &e, &err);
              std::lock_guard<std::mutex> lock(rx->mutex);
              if (!ok) rx->errors.push_back(err);
              rx->epoch_times.push_back(e.time);
              rx->epoch_sats.push_back(e.sats.size());
              return ok;
            }),
        eph(p, "p3/gnss/ephemeris", "latched_state",
            [rx](const msg::GnssEphemeris& m, const SampleInfo&) {
              p3::gnss::KeplerEphemeris e;
              std::string err;
              const bool ok = p3::gnss_msgs::FromMsg(m, &e, &err);
              std::lock_guard<std::mutex> lock(rx->mutex);
              if (!ok) rx->errors.push_back(err);
              rx->eph_sats.push_back(e.sat.ToString());
              return ok;
            }),
        truth(p, "p3/sim/truth", "output", [rx](const msg::GroundTruth& m, const SampleInfo&) {
          std::lock_guard<std::mutex> lock(rx->mutex);
          ++rx->truths;
          if (m.is_gnss_epoch()) ++rx->truth_gnss;
          rx->truth_sats += m.sats().size();
          return true;
        }) {}
  Reader<msg::PointCloudPubSubType> cloud;
  Reader<msg::GnssRawPubSubType> raw;
  Reader<msg::GnssEphemerisPubSubType> eph;
  Reader<msg::GroundTruthPubSubType> truth;
};

std::vector<std::string> SourceArgs(int domain, const std::vector<std::string>& extra) {
  std::vector<std::string> a = {BinPath("p3_sim_source"),
                                ScenarioPath(),
                                "--domain",
                                std::to_string(domain),
                                "--qos",
                                QosPath("fastdds_profiles_loopback.xml"),
                                "--duration",
                                std::to_string(kDuration)};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST(SimSourceDds, MaxModeDeliversEverySampleOfTheScenario) {
  if (!NavDataPresent()) GTEST_SKIP() << "no UrbanNav nav files under P3_SHARED_DATA_DIR";
  const Reference ref = Simulate();
  ASSERT_EQ(ref.scan_checksums.size(), 50u);  // 10 Hz x 5 s
  ASSERT_EQ(ref.epoch_times.size(), 6u);      // 1 Hz, t = 0..5 s inclusive
  ASSERT_GT(ref.ephemerides, 10u);

  Participant part(LoopbackNode(180, "test_sim_source"));
  Received rx;
  Readers readers(part, &rx);
  std::mutex status_mutex;
  msg::ComponentStatus last_status;
  int status_count = 0;
  Reader<msg::ComponentStatusPubSubType> status(
      part, "p3/status", "status", [&](const msg::ComponentStatus& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(status_mutex);
        if (m.component_name() == "p3_sim_source") last_status = m, ++status_count;
        return true;
      });

  ChildProcess source(SourceArgs(180, {"--max", "--wait-readers", "1", "--linger", "-1"}));
  // Every truth sample arrived: the run is over (the source lingers for late joiners).
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(rx.mutex);
        return rx.truths >= ref.truths;
      },
      120))
      << source.output();

  // A reader that joins after the end still gets the latest ephemeris of every satellite.
  Participant late_part(LoopbackNode(180, "late_joiner"));
  std::mutex late_mutex;
  std::map<std::string, int> late_iode;
  Reader<msg::GnssEphemerisPubSubType> late(
      late_part, "p3/gnss/ephemeris", "latched_state",
      [&](const msg::GnssEphemeris& m, const SampleInfo&) {
        std::lock_guard<std::mutex> lock(late_mutex);
        late_iode[std::string(1, m.sat().system()) + (m.sat().prn() < 10 ? "0" : "") +
                  std::to_string(m.sat().prn())] = m.iode();
        return true;
      });
  EXPECT_TRUE(WaitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(late_mutex);
        return late_iode.size() >= ref.last_iode.size();
      },
      20));
  {
    std::lock_guard<std::mutex> lock(late_mutex);
    EXPECT_EQ(late_iode, ref.last_iode);
  }
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(status_mutex);
        return status_count > 0 && last_status.published() > 0;
      },
      10));

  source.Signal(SIGINT);
  EXPECT_EQ(source.Wait(15), 0) << source.output();
  const std::string out = source.output();
  EXPECT_NE(out.find("100.0%"), std::string::npos) << out;  // the progress bar
  EXPECT_NE(out.find("published 50 scans"), std::string::npos) << out;

  std::lock_guard<std::mutex> lock(rx.mutex);
  EXPECT_TRUE(rx.errors.empty()) << rx.errors.front();
  // Clouds: all 50, in order, same content as the simulator library.
  ASSERT_EQ(rx.cloud_checksums.size(), ref.scan_checksums.size());
  for (size_t i = 0; i < ref.scan_checksums.size(); ++i) {
    EXPECT_EQ(rx.cloud_seq[i], i);
    EXPECT_EQ(rx.cloud_points[i], ref.scan_points[i]) << "scan " << i;
    EXPECT_EQ(rx.cloud_checksums[i], ref.scan_checksums[i]) << "scan " << i;
    EXPECT_NEAR(rx.cloud_stamps[i] - ref.scan_stamps[i], 0.0, 1e-9);
    EXPECT_EQ(rx.ring_counts[i], 32);
  }
  EXPECT_GT(ref.scan_points.front(), 20000u);  // a real HDL-32E sweep in a street
  // GNSS epochs at 1 Hz with their satellites.
  ASSERT_EQ(rx.epoch_times.size(), ref.epoch_times.size());
  for (size_t i = 0; i < ref.epoch_times.size(); ++i) {
    EXPECT_NEAR(rx.epoch_times[i] - ref.epoch_times[i], 0.0, 1e-9);
    EXPECT_EQ(rx.epoch_sats[i], ref.epoch_sats[i]);
    EXPECT_GT(rx.epoch_sats[i], 4u);
  }
  EXPECT_EQ(rx.eph_sats.size(), ref.ephemerides);
  // Truth: one per step (LiDAR rate + the epoch at t = 5 s), labels at every GNSS epoch.
  EXPECT_EQ(rx.truths, ref.truths);
  EXPECT_EQ(rx.truth_gnss, ref.epoch_times.size());
  EXPECT_GT(rx.truth_sats, rx.truth_gnss * 4);
  // Nothing lost or rejected on any topic.
  for (const p3::dds::ReaderBase* r : {static_cast<const p3::dds::ReaderBase*>(&readers.cloud),
                                       static_cast<const p3::dds::ReaderBase*>(&readers.raw),
                                       static_cast<const p3::dds::ReaderBase*>(&readers.truth)}) {
    EXPECT_EQ(r->stats().lost, 0u) << r->topic_name();
    EXPECT_EQ(r->stats().rejected, 0u) << r->topic_name();
  }
  std::lock_guard<std::mutex> slock(status_mutex);
  bool has_scans_counter = false;
  for (const auto& c : last_status.counters()) {
    if (c.name() == "scans_published") has_scans_counter = c.value() == 50;
  }
  EXPECT_TRUE(has_scans_counter);
}

TEST(SimSourceDds, RateFactorPacesTheSweeps) {
  if (!NavDataPresent()) GTEST_SKIP() << "no UrbanNav nav files under P3_SHARED_DATA_DIR";
  Participant part(LoopbackNode(181, "test_sim_source_rate"));
  Received rx;
  Readers readers(part, &rx);
  // 1.5 s of data at half speed: the 15 sweeps span 1.4 s of data, 2.8 s of wall time.
  // The source stays 3 s after the last sweep: on a loaded machine its end-of-run wait for
  // acknowledgements can expire before the repairs of the last 1.25 MB sweeps are through
  // (seen once in a full ctest -j2 run: fewer than 15 clouds).
  std::vector<std::string> args =
      SourceArgs(181, {"--rate", "0.5", "--wait-readers", "1", "--linger", "3"});
  args[7] = "1.5";  // --duration
  ChildProcess source(args);
  EXPECT_EQ(source.Wait(60), 0) << source.output();
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(rx.mutex);
        return rx.cloud_arrival.size() >= 15;
      },
      10))
      << rx.cloud_arrival.size() << " clouds";
  std::lock_guard<std::mutex> lock(rx.mutex);
  const double span =
      std::chrono::duration<double>(rx.cloud_arrival.back() - rx.cloud_arrival.front()).count();
  EXPECT_GT(span, 2.8 * 0.9);
  EXPECT_LT(span, 2.8 + 1.5);
  EXPECT_EQ(rx.epoch_times.size(), 2u);  // t = 0 and 1 s
}

TEST(SimSourceDds, SigintStopsARealTimeRunCleanly) {
  if (!NavDataPresent()) GTEST_SKIP() << "no UrbanNav nav files under P3_SHARED_DATA_DIR";
  Participant part(LoopbackNode(185, "test_sim_source_sigint"));
  Received rx;
  Readers readers(part, &rx);
  std::vector<std::string> args = SourceArgs(185, {"--wait-readers", "1"});
  args[7] = "60";  // the whole scenario in real time: a minute, unless interrupted
  ChildProcess source(args);
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(rx.mutex);
        return rx.cloud_seq.size() >= 3;
      },
      30))
      << source.output();
  const auto t0 = Clock::now();
  source.Signal(SIGINT);
  EXPECT_EQ(source.Wait(10), 130) << source.output();
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 3.0);
  EXPECT_NE(source.output().find("published"), std::string::npos) << source.output();
  std::lock_guard<std::mutex> lock(rx.mutex);
  EXPECT_LT(rx.cloud_seq.size(), 100u);
}

TEST(SimSourceDds, BadInputGivesClearErrors) {
  {
    ChildProcess p({BinPath("p3_sim_source")});
    EXPECT_EQ(p.Wait(20), 2);
    EXPECT_NE(p.output().find("SCENARIO.yaml"), std::string::npos) << p.output();
  }
  {
    ChildProcess p(SourceArgs(182, {"--rate", "0"}));
    EXPECT_EQ(p.Wait(20), 2);
  }
  {
    std::vector<std::string> a = SourceArgs(182, {});
    a[1] = "/nonexistent/scenario.yaml";
    ChildProcess p(a);
    EXPECT_EQ(p.Wait(20), 1);
    EXPECT_NE(p.output().find("/nonexistent/scenario.yaml"), std::string::npos) << p.output();
  }
  {
    const std::string bad = testing::TempDir() + "/bad_scenario.yaml";
    std::ofstream(bad) << "name: bad\nseed: 1\nduration_s: [1, 2\n";
    std::vector<std::string> a = SourceArgs(182, {});
    a[1] = bad;
    ChildProcess p(a);
    EXPECT_EQ(p.Wait(20), 1);
    EXPECT_NE(p.output().find(bad + ":"), std::string::npos) << p.output();
  }
  if (NavDataPresent()) {
    // Nobody listens: --wait-readers gives up with an error naming the topic (the scenario
    // must load first, and it reads the shared nav files).
    ChildProcess p(SourceArgs(183, {"--wait-readers", "1", "--wait-timeout", "1"}));
    EXPECT_EQ(p.Wait(60), 1);
    EXPECT_NE(p.output().find("p3/lidar/points"), std::string::npos) << p.output();
  }
}

// --wait-participants names the one missing and who is there: a reader of participant
// "test_sim_source_named" is seen, "p3_no_such_node" never comes.
TEST(SimSourceDds, WaitForParticipantsNamesTheMissingOne) {
  if (!NavDataPresent()) GTEST_SKIP() << "no UrbanNav nav files under P3_SHARED_DATA_DIR";
  Participant part(LoopbackNode(184, "test_sim_source_named"));
  Received rx;
  Readers readers(part, &rx);
  {
    ChildProcess p(SourceArgs(184, {"--wait-participants", "p3_no_such_node,test_sim_source_named",
                                    "--wait-timeout", "3"}));
    EXPECT_EQ(p.Wait(60), 1);
    const std::string out = p.output();
    EXPECT_NE(out.find("no reader of participant 'p3_no_such_node'"), std::string::npos) << out;
    EXPECT_EQ(out.find("participant 'test_sim_source_named'"), std::string::npos) << out;
    EXPECT_NE(out.find("readers seen on p3/lidar/points: test_sim_source_named"), std::string::npos)
        << out;
  }
  {  // the named reader is there: the run goes on (and ends after its 5 s at --max)
    ChildProcess p(SourceArgs(
        184, {"--max", "--wait-participants", "test_sim_source_named", "--wait-timeout", "10"}));
    EXPECT_EQ(p.Wait(60), 0) << p.output();
  }
}

}  // namespace
