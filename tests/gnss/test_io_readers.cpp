// Readers on the real files of $P3_SHARED_DATA_DIR/gnss.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "p3/gnss/dcb.h"
#include "p3/gnss/file_kind.h"
#include "p3/gnss/ionex.h"
#include "p3/gnss/rinex_clock.h"
#include "p3/gnss/rinex_nav.h"
#include "p3/gnss/rinex_obs.h"
#include "p3/gnss/sp3.h"
#include "test_io_util.h"

namespace p3::gnss {
namespace {

TEST(RinexObs, UrbanNav303) {
  P3_REQUIRE_DATA(path, "urbannav-hk-tst-20190428/COM3_190428_124409.obs");
  const RinexObsFile f = ReadRinexObs(path);
  EXPECT_TRUE(f.warnings.empty());
  EXPECT_NEAR(f.header.version, 3.03, 1e-9);
  ASSERT_EQ(f.epochs.size(), 1760u);
  const ObsEpoch& e0 = f.epochs[0];
  ASSERT_EQ(e0.sats.size(), 8u);
  EXPECT_EQ(e0.sats[0].sat.ToString(), "G02");
  const SignalObs* s = e0.sats[0].Find("1C");
  ASSERT_NE(s, nullptr);
  EXPECT_DOUBLE_EQ(s->pseudorange_m, 21600712.022);
  EXPECT_TRUE(s->has_phase);
  EXPECT_NEAR(s->carrier_phase_cyc, 113512506.876, 1e-6);
  EXPECT_EQ(s->lli, 3);
  EXPECT_DOUBLE_EQ(s->cn0_dbhz, 27.0);
  // G19: blank phase with LLI 3.
  const SignalObs* g19 = e0.sats[2].Find("1C");
  ASSERT_NE(g19, nullptr);
  EXPECT_EQ(e0.sats[2].sat.ToString(), "G19");
  EXPECT_FALSE(g19->has_phase);
  EXPECT_EQ(g19->lli, 3);
  // BeiDou B1I as "2I".
  EXPECT_EQ(e0.sats[6].sat.ToString(), "C11");
  ASSERT_NE(e0.sats[6].Find("2I"), nullptr);
  const core::CalendarTime c = core::CalendarFromGpsTime(e0.time);
  EXPECT_EQ(c.hour, 12);
  EXPECT_EQ(c.minute, 44);
  EXPECT_NEAR(c.second, 33.997, 1e-6);
}

}  // namespace
}  // namespace p3::gnss

namespace p3::gnss {
namespace {

TEST(RinexObs, Rinex211SlacWithContinuationLines) {
  P3_REQUIRE_DATA(path, "slac-20210428/slac1180.21o");
  const RinexObsFile f = ReadRinexObs(path);
  EXPECT_TRUE(f.warnings.empty());
  EXPECT_NEAR(f.header.version, 2.11, 1e-9);
  EXPECT_EQ(f.header.marker_name, "SLAC");
  EXPECT_GT(f.header.approx_pos_ecef_m.norm(), 6.3e6);
  ASSERT_EQ(f.epochs.size(), 241u);  // 19:00-21:00 inclusive at 30 s
  std::set<char> systems;
  size_t with_l2 = 0, nsat = 0;
  for (const auto& e : f.epochs) {
    for (const auto& s : e.sats) {
      systems.insert(static_cast<char>(s.sat.system));
      ++nsat;
      const SignalObs* l2 = s.Find("2");
      if (l2 && l2->has_phase) ++with_l2;
    }
  }
  EXPECT_TRUE(systems.count('G') && systems.count('R') && systems.count('E'));
  EXPECT_GT(with_l2, nsat / 2);
  EXPECT_GT(f.epochs[0].sats.size(), 12u);  // satellite list continued on a second line
}

TEST(RinexObs, Rinex210Geonet) {
  for (const char* rel : {"geonet-20050402/07590920.05o", "geonet-20050402/30400920.05o"}) {
    P3_REQUIRE_DATA(path, rel);
    const RinexObsFile f = ReadRinexObs(path);
    EXPECT_TRUE(f.warnings.empty()) << rel;
    EXPECT_NEAR(f.header.version, 2.10, 1e-9);
    ASSERT_GT(f.epochs.size(), 100u) << rel;
    const SatObs& s = f.epochs[0].sats[0];
    EXPECT_EQ(s.sat.system, System::kGps);
    const SignalObs* c1 = s.Find("1C");
    ASSERT_NE(c1, nullptr);
    EXPECT_GT(c1->pseudorange_m, 1.9e7);
    EXPECT_LT(c1->pseudorange_m, 2.7e7);
    EXPECT_TRUE(c1->has_phase);
  }
}

TEST(RinexNav, Gps302AndBeidou302) {
  P3_REQUIRE_DATA(gps, "urbannav-hk-tst-20190428/hksc1180.19n");
  P3_REQUIRE_DATA(bds, "urbannav-hk-tst-20190428/hksc1180.19b");
  const RinexNavFile g = ReadRinexNav(gps);
  EXPECT_TRUE(g.warnings.empty());
  ASSERT_GT(g.nav.kepler.size(), 50u);
  ASSERT_TRUE(g.nav.params.klobuchar_gps.has_value());
  EXPECT_DOUBLE_EQ((*g.nav.params.klobuchar_gps)[0], 9.3132e-09);
  EXPECT_DOUBLE_EQ((*g.nav.params.klobuchar_gps)[7], -3.2768e+05);
  EXPECT_EQ(g.nav.params.leap_seconds, 18);
  const KeplerEphemeris& e = g.nav.kepler[0];
  EXPECT_EQ(e.sat.ToString(), "G01");
  EXPECT_NEAR(e.sqrt_a, 5153.657373428, 1e-9);
  EXPECT_EQ(e.week, 2050);
  EXPECT_NEAR(e.toe - e.toc, 0.0, 1e-9);  // toe 561600 = 2019-04-27 12:00 GPST
  const RinexNavFile b = ReadRinexNav(bds);
  EXPECT_TRUE(b.warnings.empty());
  ASSERT_TRUE(b.nav.params.klobuchar_bds.has_value());
  EXPECT_DOUBLE_EQ((*b.nav.params.klobuchar_bds)[4], 1.2493e+05);
  ASSERT_GT(b.nav.kepler.size(), 50u);
  const KeplerEphemeris& c = b.nav.kepler[0];
  EXPECT_EQ(c.sat.ToString(), "C01");
  EXPECT_EQ(c.week, 694);
  EXPECT_NEAR(c.tgd_s[0], 1.42e-8, 1e-12);
  EXPECT_NEAR(c.tgd_s[1], -1.04e-8, 1e-12);
  // toc 2019-04-27 23:00 BDT = 23:00:14 GPST; toe BDT sow 601200 -> same instant.
  const core::CalendarTime cal = core::CalendarFromGpsTime(c.toc);
  EXPECT_EQ(cal.hour, 23);
  EXPECT_NEAR(cal.second, 14.0, 1e-9);
  EXPECT_NEAR(c.toe - c.toc, 0.0, 1e-9);
}

TEST(RinexNav, Rinex2GpsFiles) {
  for (const char* rel : {"igs-20100701/brdc1820.10n", "slac-20210428/brdc1180.21n",
                          "geonet-20050402/07590920.05n", "geonet-20050402/30400920.05n"}) {
    P3_REQUIRE_DATA(path, rel);
    const RinexNavFile f = ReadRinexNav(path);
    EXPECT_TRUE(f.warnings.empty()) << rel;
    EXPECT_EQ(f.system, 'G');
    EXPECT_GT(f.nav.kepler.size(), 20u) << rel;
    for (const auto& e : f.nav.kepler) {
      ASSERT_GT(e.sqrt_a, 5000) << rel << " " << e.sat.ToString();
      ASSERT_LT(std::fabs(e.toe - e.toc), 7200.0) << rel << " " << e.sat.ToString();
    }
  }
}

TEST(Sp3, IgsSp3cAndCodeSp3d) {
  P3_REQUIRE_DATA(igs, "igs-20100701/igs15904.sp3");
  P3_REQUIRE_DATA(cod, "slac-20210428/COD0MGXFIN_20211180000_01D_05M_ORB.SP3");
  const Sp3Data a = ReadSp3(igs);
  EXPECT_TRUE(a.warnings.empty());
  EXPECT_EQ(a.version, 'c');
  EXPECT_EQ(a.epochs.size(), 96u);
  EXPECT_DOUBLE_EQ(a.interval_s, 900.0);
  EXPECT_EQ(a.sats.size(), 32u);
  const Sp3Point& g01 = a.sats.at(*Sat::Parse("G01"))[0];
  EXPECT_TRUE(g01.has_pos);
  EXPECT_FALSE(g01.has_clock);  // 999999.999999
  EXPECT_NEAR(g01.pos_m.x(), 18392619.117, 1e-6);
  const Sp3Data d = ReadSp3(cod);
  EXPECT_TRUE(d.warnings.empty());
  EXPECT_EQ(d.version, 'd');
  EXPECT_DOUBLE_EQ(d.interval_s, 300.0);
  EXPECT_EQ(d.sats.size(), 116u);
  EXPECT_TRUE(d.sats.count(*Sat::Parse("C46")));
  EXPECT_TRUE(d.sats.count(*Sat::Parse("J03")));
  EXPECT_EQ(d.epochs.size(), 73u);  // 18:00-24:00 inclusive every 5 min
}

TEST(SatParse, RefusesMoreThanThreePrnDigits) {
  EXPECT_EQ(Sat::Parse("G05")->prn, 5);
  EXPECT_EQ(Sat::Parse("S120")->prn, 120);
  EXPECT_FALSE(Sat::Parse("G6666666666").has_value());  // was a signed overflow (fuzz_antex)
  EXPECT_FALSE(Sat::Parse("G1234").has_value());
}

TEST(RinexClock, Igs300AndCode304) {
  P3_REQUIRE_DATA(igs, "igs-20100701/igs15904.clk");
  P3_REQUIRE_DATA(cod, "slac-20210428/COD0MGXFIN_20211180000_01D_30S_CLK.CLK");
  const RinexClockData a = ReadRinexClock(igs, true);
  EXPECT_TRUE(a.warnings.empty());
  EXPECT_NEAR(a.version, 3.00, 1e-9);
  EXPECT_GE(a.sats.size(), 30u);
  ASSERT_TRUE(a.sats.count(*Sat::Parse("G02")));
  EXPECT_NEAR(a.sats.at(*Sat::Parse("G02")).bias_s[0], 2.691084288582e-04, 1e-16);
  EXPECT_TRUE(a.stations.count("ABPO"));
  const RinexClockData c = ReadRinexClock(cod);
  EXPECT_TRUE(c.warnings.empty());
  EXPECT_NEAR(c.version, 3.04, 1e-9);
  EXPECT_TRUE(c.stations.empty());
  ASSERT_TRUE(c.sats.count(*Sat::Parse("C06")));
  const ClockSeries& s = c.sats.at(*Sat::Parse("C06"));
  EXPECT_NEAR(s.bias_s[0], 0.326868022879e-03, 1e-15);
  EXPECT_EQ(s.times.size(), 121u);  // 19:30-20:30 every 30 s
  EXPECT_DOUBLE_EQ(s.times[1] - s.times[0], 30.0);
  const RinexClockData cs = ReadRinexClock(cod, true);
  EXPECT_TRUE(cs.stations.count("WAB200CHE"));  // 9-character station names of 3.04
}

TEST(Ionex, Igs2010) {
  P3_REQUIRE_DATA(path, "ionex-2010/igrg3380.10i");
  const Ionex x = Ionex::Read(path);
  EXPECT_TRUE(x.warnings().empty());
  ASSERT_EQ(x.maps().size(), 13u);
  EXPECT_EQ(x.nlat(), 71);
  EXPECT_EQ(x.nlon(), 73);
  EXPECT_DOUBLE_EQ(x.layer_height_km(), 450.0);
  EXPECT_NEAR(x.NodeTec(0, 0, 0), 4.2, 1e-6);  // first value 42 x 10^-1
  EXPECT_FALSE(x.maps()[0].rms.empty());
  EXPECT_DOUBLE_EQ(x.maps()[1].epoch - x.maps()[0].epoch, 7200.0);
}

TEST(Dcb, CodeMonthly) {
  P3_REQUIRE_DATA(p1c1, "code-dcb-202011/P1C12011.DCB");
  P3_REQUIRE_DATA(p1p2, "code-dcb-202011/P1P22011.DCB");
  CodeBiases b;
  b.Read(p1c1);
  b.Read(p1p2);
  ASSERT_TRUE(b.P1C1_s(*Sat::Parse("G01")).has_value());
  EXPECT_NEAR(*b.P1C1_s(*Sat::Parse("G01")), 1.496e-9, 1e-15);
  EXPECT_NEAR(*b.P1P2_s(*Sat::Parse("G01")), -6.858e-9, 1e-15);
  EXPECT_NEAR(*b.P1P2_s(*Sat::Parse("R24")), 0.794e-9, 1e-15);
  EXPECT_FALSE(b.P1C1_s(*Sat::Parse("E01")).has_value());
  EXPECT_GT(b.size(), 50u);
}

TEST(FileKind, AllSharedFiles) {
  const std::vector<std::pair<const char*, FileKind>> files = {
      {"urbannav-hk-tst-20190428/COM3_190428_124409.obs", FileKind::kRinexObs},
      {"urbannav-hk-tst-20190428/hksc1180.19b", FileKind::kRinexNav},
      {"slac-20210428/slac1180.21o", FileKind::kRinexObs},
      {"slac-20210428/brdc1180.21n", FileKind::kRinexNav},
      {"slac-20210428/COD0MGXFIN_20211180000_01D_05M_ORB.SP3", FileKind::kSp3},
      {"slac-20210428/COD0MGXFIN_20211180000_01D_30S_CLK.CLK", FileKind::kRinexClock},
      {"igs-20100701/igs15904.clk", FileKind::kRinexClock},
      {"ionex-2010/igrg3380.10i", FileKind::kIonex},
      {"code-dcb-202011/P1C12011.DCB", FileKind::kCodeDcb},
  };
  for (const auto& [rel, kind] : files) {
    P3_REQUIRE_DATA(path, rel);
    EXPECT_EQ(DetectFileKind(path), kind) << rel;
  }
}

}  // namespace
}  // namespace p3::gnss
