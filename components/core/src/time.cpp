#include "p3/core/time.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace p3::core {
namespace {

// Days from 1970-01-01 to a civil date (proleptic Gregorian), H. Hinnant's algorithm.
int64_t DaysFromCivil(int y, int m, int d) {
  y -= m <= 2;
  const int64_t era = (y >= 0 ? y : y - 399) / 400;
  const int64_t yoe = y - era * 400;
  const int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

void CivilFromDays(int64_t z, int* y, int* m, int* d) {
  z += 719468;
  const int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const int64_t doe = z - era * 146097;
  const int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const int64_t mp = (5 * doy + 2) / 153;
  *d = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  *m = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  *y = static_cast<int>(yoe + era * 400 + (*m <= 2));
}

const int64_t kGpsEpochDays = DaysFromCivil(1980, 1, 6);

struct LeapEntry {
  int year, month, day, gpst_minus_utc;
};
// Dates (UTC) from which GPST - UTC takes the given value (IERS Bulletin C).
constexpr std::array<LeapEntry, 18> kLeaps = {{{1981, 7, 1, 1},
                                               {1982, 7, 1, 2},
                                               {1983, 7, 1, 3},
                                               {1985, 7, 1, 4},
                                               {1988, 1, 1, 5},
                                               {1990, 1, 1, 6},
                                               {1991, 1, 1, 7},
                                               {1992, 7, 1, 8},
                                               {1993, 7, 1, 9},
                                               {1994, 7, 1, 10},
                                               {1996, 1, 1, 11},
                                               {1997, 7, 1, 12},
                                               {1999, 1, 1, 13},
                                               {2006, 1, 1, 14},
                                               {2009, 1, 1, 15},
                                               {2012, 7, 1, 16},
                                               {2015, 7, 1, 17},
                                               {2017, 1, 1, 18}}};

}  // namespace

GpsTime GpsTime::FromWeekTow(int week, double tow_s) {
  GpsTime t;
  t.sec = static_cast<int64_t>(week) * 604800;
  return t + tow_s;
}

GpsTime GpsTime::FromSeconds(double s) {
  GpsTime t;
  return t + s;
}

int GpsTime::Week() const { return static_cast<int>(std::floor(sec / kSecondsPerWeek)); }

double GpsTime::Tow() const {
  return static_cast<double>(sec - static_cast<int64_t>(Week()) * 604800) + frac_s;
}

double GpsTime::Seconds() const { return static_cast<double>(sec) + frac_s; }

GpsTime GpsTime::operator+(double dt_s) const {
  GpsTime t = *this;
  const double whole = std::floor(dt_s);
  t.sec += static_cast<int64_t>(whole);
  t.frac_s += dt_s - whole;
  const double carry = std::floor(t.frac_s);
  t.sec += static_cast<int64_t>(carry);
  t.frac_s -= carry;
  return t;
}

double GpsTime::operator-(const GpsTime& o) const {
  return static_cast<double>(sec - o.sec) + (frac_s - o.frac_s);
}

GpsTime GpsTimeFromCalendar(const CalendarTime& c) {
  const int64_t days = DaysFromCivil(c.year, c.month, c.day) - kGpsEpochDays;
  GpsTime t;
  t.sec = days * 86400 + c.hour * 3600 + c.minute * 60;
  return t + c.second;
}

CalendarTime CalendarFromGpsTime(const GpsTime& t) {
  CalendarTime c;
  const int64_t days = static_cast<int64_t>(std::floor(t.sec / kSecondsPerDay));
  int64_t rem = t.sec - days * 86400;
  CivilFromDays(days + kGpsEpochDays, &c.year, &c.month, &c.day);
  c.hour = static_cast<int>(rem / 3600);
  rem -= c.hour * 3600;
  c.minute = static_cast<int>(rem / 60);
  c.second = static_cast<double>(rem - c.minute * 60) + t.frac_s;
  return c;
}

int LeapSecondsAtUtc(const CalendarTime& utc) {
  const int64_t day = DaysFromCivil(utc.year, utc.month, utc.day);
  int leap = 0;
  for (const auto& e : kLeaps) {
    if (day >= DaysFromCivil(e.year, e.month, e.day)) leap = e.gpst_minus_utc;
  }
  return leap;
}

GpsTime GpsTimeFromUtc(const CalendarTime& utc) {
  return GpsTimeFromCalendar(utc) + LeapSecondsAtUtc(utc);
}

CalendarTime UtcFromGpsTime(const GpsTime& t) {
  // The leap count at t - leap is the same as at t except inside the leap second itself.
  CalendarTime guess = CalendarFromGpsTime(t + (-18.0));
  const int leap = LeapSecondsAtUtc(guess);
  return CalendarFromGpsTime(t + (-static_cast<double>(leap)));
}

GpsTime GpsTimeFromBdt(int bdt_week, double bdt_sow) {
  return GpsTime::FromWeekTow(bdt_week + kBdtWeekOffset, bdt_sow) + (-kBdtMinusGpst_s);
}

void BdtFromGpsTime(const GpsTime& t, int* bdt_week, double* bdt_sow) {
  const GpsTime b = t + kBdtMinusGpst_s;
  *bdt_week = b.Week() - kBdtWeekOffset;
  *bdt_sow = b.Tow();
}

int DayOfYear(const GpsTime& t) {
  const CalendarTime c = CalendarFromGpsTime(t);
  return static_cast<int>(DaysFromCivil(c.year, c.month, c.day) - DaysFromCivil(c.year, 1, 1)) + 1;
}

std::string FormatGpsTime(const GpsTime& t, int decimals) {
  const CalendarTime c = CalendarFromGpsTime(t);
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%04d-%02d-%02dT%02d:%02d:%0*.*f", c.year, c.month, c.day, c.hour,
                c.minute, decimals > 0 ? decimals + 3 : 2, decimals, c.second);
  return buf;
}

double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

}  // namespace p3::core
