// GNSS time scales (IS-GPS-200 section 20.3.3.5.2.4, BDS ICD 5.1, Galileo OS SIS ICD 5.1.2).
// The project's one clock is GPST; other scales convert through it.
#pragma once

#include <cstdint>
#include <string>

namespace p3::core {

constexpr double kSecondsPerWeek = 604800.0;
constexpr double kSecondsPerDay = 86400.0;
constexpr double kBdtMinusGpst_s = -14.0;  // BDT = GPST - 14 s (BDS ICD 5.1)
constexpr int kBdtWeekOffset = 1356;       // BDT week 0 = GPS week 1356
constexpr int kGstWeekOffset = 1024;       // GST week 0 = GPS week 1024 (GST = GPST)

// A GPST instant as whole seconds plus fraction, so that sub-ns precision survives the
// ~1.4e9 s since the GPS epoch (a plain double keeps only ~0.2 us).
struct GpsTime {
  int64_t sec = 0;    // whole seconds since 1980-01-06T00:00:00 GPST
  double frac_s = 0;  // [0, 1)

  static GpsTime FromWeekTow(int week, double tow_s);
  static GpsTime FromSeconds(double seconds_since_epoch);
  int Week() const;
  double Tow() const;      // seconds of week [0, 604800)
  double Seconds() const;  // seconds since the GPS epoch (double; ~0.2 us precision)
  GpsTime operator+(double dt_s) const;
  GpsTime& operator+=(double dt_s) { return *this = *this + dt_s; }
  double operator-(const GpsTime& other) const;  // difference [s], full precision
  bool operator<(const GpsTime& o) const { return (*this - o) < 0; }
  bool operator<=(const GpsTime& o) const { return (*this - o) <= 0; }
  bool operator==(const GpsTime& o) const { return sec == o.sec && frac_s == o.frac_s; }
  bool operator!=(const GpsTime& o) const { return !(*this == o); }
};

// Calendar date-time (no time scale attached).
struct CalendarTime {
  int year = 1980, month = 1, day = 6, hour = 0, minute = 0;
  double second = 0;
};

// Calendar date-time read as GPST (RINEX observation epochs are in GPST for GPS files).
GpsTime GpsTimeFromCalendar(const CalendarTime& cal);
CalendarTime CalendarFromGpsTime(const GpsTime& t);

// GPST - UTC leap seconds at a UTC instant (IERS Bulletin C table, 1981..2017).
int LeapSecondsAtUtc(const CalendarTime& utc);
GpsTime GpsTimeFromUtc(const CalendarTime& utc);
CalendarTime UtcFromGpsTime(const GpsTime& t);

// BDT (BeiDou time) week/sow <-> GPST.
GpsTime GpsTimeFromBdt(int bdt_week, double bdt_sow);
void BdtFromGpsTime(const GpsTime& t, int* bdt_week, double* bdt_sow);

// Day of year (1..366) of a GPST instant.
int DayOfYear(const GpsTime& t);

// ISO-8601 like "2019-04-28T12:44:34.000" in GPST.
std::string FormatGpsTime(const GpsTime& t, int decimals = 3);

// CPU time of the calling thread [ms] (stage timing: on a shared machine it leaves out the time
// spent waiting for a core).
double ThreadCpuMs();

}  // namespace p3::core
