#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "p3/core/time.h"

using namespace p3::core;

TEST(Time, UrbanNavEpochWeekTow) {
  // 2019-04-28 12:44:34 GPST is GPS week 2051, day 0 (Sunday), tow 45874 s.
  const GpsTime t = GpsTimeFromCalendar({2019, 4, 28, 12, 44, 34.0});
  EXPECT_EQ(t.Week(), 2051);
  EXPECT_DOUBLE_EQ(t.Tow(), 45874.0);
  const CalendarTime c = CalendarFromGpsTime(t);
  EXPECT_EQ(c.year, 2019);
  EXPECT_EQ(c.month, 4);
  EXPECT_EQ(c.day, 28);
  EXPECT_EQ(c.hour, 12);
  EXPECT_DOUBLE_EQ(c.second, 34.0);
  EXPECT_EQ(DayOfYear(t), 118);
}

TEST(Time, LeapSeconds) {
  EXPECT_EQ(LeapSecondsAtUtc({2016, 12, 31, 23, 59, 59}), 17);
  EXPECT_EQ(LeapSecondsAtUtc({2017, 1, 1, 0, 0, 0}), 18);
  EXPECT_EQ(LeapSecondsAtUtc({1980, 1, 6, 0, 0, 0}), 0);
  const GpsTime g = GpsTimeFromUtc({2019, 4, 28, 0, 0, 0});
  EXPECT_DOUBLE_EQ(g - GpsTimeFromCalendar({2019, 4, 28, 0, 0, 0}), 18.0);
  const CalendarTime u = UtcFromGpsTime(g);
  EXPECT_EQ(u.hour, 0);
  EXPECT_DOUBLE_EQ(u.second, 0.0);
}

TEST(Time, BeidouTime) {
  const GpsTime t = GpsTime::FromWeekTow(2051, 45874.0);
  int w = 0;
  double sow = 0;
  BdtFromGpsTime(t, &w, &sow);
  EXPECT_EQ(w, 695);
  EXPECT_DOUBLE_EQ(sow, 45860.0);
  EXPECT_DOUBLE_EQ(GpsTimeFromBdt(w, sow) - t, 0.0);
}

TEST(Time, SubNanosecondArithmetic) {
  const GpsTime t = GpsTime::FromWeekTow(2050, 45874.0) + 0.075123456789;
  const GpsTime u = t + 1e-10;
  EXPECT_NEAR(u - t, 1e-10, 1e-15);
  EXPECT_TRUE(t < u);
  EXPECT_NEAR((t + (-604800.0)).Tow(), t.Tow(), 1e-12);
}

TEST(Time, ThreadCpuMsCountsWorkNotSleep) {
  const double t0 = ThreadCpuMs();
  volatile double x = 0;
  for (int i = 0; i < 20000000; ++i) x = x + 1e-9 * i;
  const double t1 = ThreadCpuMs();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const double t2 = ThreadCpuMs();
  EXPECT_GT(t1 - t0, 1.0);   // 20M additions take well over 1 ms of CPU
  EXPECT_LT(t2 - t1, 10.0);  // a 50 ms sleep uses (almost) none
}
