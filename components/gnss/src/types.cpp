#include "p3/gnss/types.h"

#include <cctype>
#include <cstdio>

namespace p3::gnss {

std::string Sat::ToString() const {
  char buf[8];
  std::snprintf(buf, sizeof(buf), "%c%02d", static_cast<char>(system), prn);
  return buf;
}

std::optional<Sat> Sat::Parse(const std::string& s) {
  if (s.empty()) return std::nullopt;
  Sat sat;
  size_t i = 0;
  if (std::isalpha(static_cast<unsigned char>(s[0]))) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
    if (std::string("GREJCSI").find(c) == std::string::npos) return std::nullopt;
    sat.system = static_cast<System>(c);
    i = 1;
  }
  int prn = 0, digits = 0;
  for (; i < s.size(); ++i) {
    if (s[i] == ' ' && digits == 0) continue;
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) return std::nullopt;
    if (digits == 3) return std::nullopt;  // PRNs have at most 3 digits (RINEX 3.04 3.5)
    prn = prn * 10 + (s[i] - '0');
    ++digits;
  }
  if (digits == 0 || prn <= 0) return std::nullopt;
  sat.prn = prn;
  return sat;
}

bool IsBeidouGeo(const Sat& sat) {
  return sat.system == System::kBeidou && (sat.prn <= 5 || sat.prn >= 59);
}

const SignalObs* SatObs::Find(const std::string& code) const {
  for (const auto& s : signals) {
    if (s.code == code) return &s;
  }
  if (code.size() == 1) {
    for (const auto& s : signals) {
      if (!s.code.empty() && s.code[0] == code[0]) return &s;
    }
  }
  return nullptr;
}

}  // namespace p3::gnss
