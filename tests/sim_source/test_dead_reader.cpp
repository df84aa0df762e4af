// No stall on a dead peer (issue 13): p3_sim_source publishes in real time to a reader in
// another process (p3_passthrough) and to this test's readers; the other process is killed
// with SIGKILL mid-run. The source must keep >= 99% of its rate (its reliable writers must not
// wait for the dead reader's acknowledgements: 0 steps late), the surviving reader gets the
// clouds without a gap or a loss, and the dead reader is noticed (unmatched) within 3 s.
// The source runs on the UDP-only participant profile: over shared memory, Fast DDS 2.9 delayed
// the delivery to the surviving reader by up to 0.9 s around the removal of the SIGKILLed
// participant (once in 16 runs delivery stopped altogether), a transport issue measured in
// docs/results/reliability.md, not the source's pacing, which this tests.
// Loopback QoS; domain 186.
#include <gtest/gtest.h>
#include <p3msgs/gnssPubSubTypes.h>
#include <p3msgs/pointcloudPubSubTypes.h>
#include <p3msgs/posePubSubTypes.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "p3/dds/pubsub.h"
#include "p3/dds/testing/child_process.h"

namespace {

namespace msg = p3loam::msg;
using p3::dds::testing::BinPath;
using p3::dds::testing::ChildProcess;
using p3::dds::testing::LoopbackNode;
using p3::dds::testing::QosPath;
using Clock = std::chrono::steady_clock;

constexpr double kDuration = 12.0;  // s of data at 10 Hz LiDAR, 1 Hz GNSS
constexpr double kKillAfter = 3.0;  // s after the first cloud

std::string ScenarioPath() {
  const char* src = std::getenv("P3_SOURCE_DIR");
  return std::string(src ? src : ".") + "/tools/sim/scenarios/urban-canyon-small.yaml";
}

bool NavDataPresent() {
  const char* d = std::getenv("P3_SHARED_DATA_DIR");
  return std::filesystem::exists(std::string(d ? d : "../shared/data") +
                                 "/gnss/urbannav-hk-tst-20190428/hksc1180.19n");
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Real-time factor of the source: 1, or 0.25 in the sanitizer build (build-asan), whose
// simulator computes only 0.4-0.6 s of data per second and so could not keep any rate.
double SourceRate() { return std::getenv("P3_SANITIZED") ? 0.25 : 1.0; }

}  // namespace

TEST(DeadReader, RealTimeSourceKeepsItsRateAfterKill9OfAReader) {
  if (!NavDataPresent()) GTEST_SKIP() << "no navigation data in P3_SHARED_DATA_DIR";
  const int domain = 186;
  p3::dds::Participant p(LoopbackNode(domain, "surviving_reader"));
  std::mutex mutex;
  std::vector<Clock::time_point> arrival;
  std::vector<uint64_t> seqs;
  p3::dds::Reader<msg::PointCloudPubSubType> clouds(p, "p3/lidar/points", "sensor_cloud",
                                                    [&](const msg::PointCloud& m, const auto&) {
                                                      std::lock_guard<std::mutex> lock(mutex);
                                                      arrival.push_back(Clock::now());
                                                      seqs.push_back(m.header().seq());
                                                      return true;
                                                    });
  p3::dds::Reader<msg::GnssRawPubSubType> raw(
      p, "p3/gnss/raw", "gnss_epoch", [](const msg::GnssRaw&, const auto&) { return true; });
  // A probe: how long until this participant forgets the killed one (its reader unmatched).
  p3::dds::Writer<msg::PoseWithCovPubSubType> probe(p, "p3/lidar/pose", "output");
  // The victim: a reader of every data topic in another process.
  ChildProcess victim({BinPath("p3_passthrough"), "--domain", std::to_string(domain), "--qos",
                       QosPath("fastdds_profiles_loopback.xml"), "--topics",
                       "p3/lidar/points,p3/gnss/raw,p3/gnss/ephemeris,p3/sim/truth,p3/lidar/pose",
                       "--no-republish", "--report", "0", "--log-level", "warn"});
  const double rate = SourceRate();
  char duration[32], rate_text[32];
  std::snprintf(duration, sizeof duration, "%.0f", kDuration);
  std::snprintf(rate_text, sizeof rate_text, "%.2f", rate);
  ChildProcess source({BinPath("p3_sim_source"), ScenarioPath(), "--domain", std::to_string(domain),
                       "--qos", QosPath("fastdds_profiles_loopback.xml"), "--rate", rate_text,
                       "--duration", duration, "--wait-topic-readers",
                       "p3/lidar/points=2,p3/gnss/raw=2", "--no-progress", "--log-level", "info",
                       "--profile", "participant_udp"});
  // Kill the victim kKillAfter s after the first cloud.
  Clock::time_point first{}, killed{};
  for (int i = 0; i < 3000; ++i) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!arrival.empty()) first = arrival.front();
    }
    if (first != Clock::time_point{} && Seconds(Clock::now() - first) >= kKillAfter / rate) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_NE(first, Clock::time_point{}) << source.output() << victim.output();
  ASSERT_TRUE(victim.running()) << victim.output();
  ASSERT_EQ(probe.matched(), 1);
  victim.Signal(SIGKILL);
  killed = Clock::now();
  ASSERT_EQ(victim.Wait(5), 128 + SIGKILL);
  while (probe.matched() > 0 && Seconds(Clock::now() - killed) < 10) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double noticed_s = Seconds(Clock::now() - killed);
  ASSERT_EQ(source.Wait(kDuration / rate + 30), 0) << source.output();

  const std::string& out = source.output();
  std::printf("%s\n", out.c_str());
  // "... in 12.03 s (10.0 scans/s); 0 write failures, N ack timeouts, 0 late"
  unsigned long long scans = 0, epochs = 0;
  double publish_s = 0;
  const size_t at = out.find("published ");
  ASSERT_NE(at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "published %llu scans (%*[0-9] points), %llu GNSS epochs",
                        &scans, &epochs),
            2)
      << out;
  const size_t in = out.find(" samples in ", at);
  ASSERT_NE(in, std::string::npos) << out;
  publish_s = std::atof(out.c_str() + in + 12);
  // "..., N ack timeouts, L late": steps the source published more than 0.1 s behind schedule.
  const size_t late_at = out.find(" late", in);
  ASSERT_NE(late_at, std::string::npos) << out;
  const size_t late_from = out.rfind(' ', late_at - 1) + 1;
  const long late = std::atol(out.c_str() + late_from);
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_GE(arrival.size(), 2u);
  // Rate kept: the clouds span (scans - 1) / 10 Hz of data; their arrivals at the surviving
  // reader must span no more than that / (0.99 rate).
  const double data_span = (static_cast<double>(scans) - 1) / 10.0 / rate;
  const double rate_ratio = data_span / Seconds(arrival.back() - arrival.front());
  double max_gap_after_kill = 0, gap_at = 0;
  size_t after = 0;
  for (size_t i = 1; i < arrival.size(); ++i) {
    if (arrival[i] < killed) continue;
    ++after;
    const double gap = Seconds(arrival[i] - arrival[i - 1]);
    if (gap > max_gap_after_kill) {
      max_gap_after_kill = gap;
      gap_at = Seconds(arrival[i - 1] - killed);
    }
  }
  std::printf(
      "MEASURED published %llu scans, %llu epochs; source publish phase %.2f s for %.1f s of data; "
      "surviving reader: arrivals span %.3f s for %.1f s of clouds (rate ratio %.4f); after the "
      "kill %zu clouds, largest gap %.3f s starting %.3f s after the kill; dead reader "
      "noticed after %.2f s; source late steps %ld\n",
      scans, epochs, publish_s, kDuration, Seconds(arrival.back() - arrival.front()), data_span,
      rate_ratio, after, max_gap_after_kill, gap_at, noticed_s, late);
  EXPECT_LE(noticed_s, 3.0);  // participant lease of qos/ (2.5 s)
  EXPECT_GE(rate_ratio, 0.99) << out;
  EXPECT_EQ(late, 0) << out;  // never 0.1 s behind schedule (before: 56 late steps)
  // Before: 1 s acknowledgement waits on the dead reader, a 2.0 s gap. Measured now over UDP
  // 0.13-0.19 s (a cloud every 0.1 s).
  EXPECT_LT(max_gap_after_kill, 0.3 / rate) << out;
  // The surviving reader gets everything, in order.
  EXPECT_EQ(arrival.size(), scans);
  EXPECT_EQ(clouds.stats().lost, 0u);
  for (size_t i = 0; i < seqs.size(); ++i) EXPECT_EQ(seqs[i], i);
  EXPECT_EQ(raw.stats().received, epochs);
  std::printf("MEASURED surviving reader: %zu clouds received, %llu lost; %llu epochs received\n",
              arrival.size(), static_cast<unsigned long long>(clouds.stats().lost),
              static_cast<unsigned long long>(raw.stats().received));
}
