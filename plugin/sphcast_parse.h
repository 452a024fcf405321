/* -*- c++ -*- ----------------------------------------------------------
   sphcast: argument parsing that names the command and the offending word in every error.
------------------------------------------------------------------------- */

#ifndef SPHCAST_PARSE_H
#define SPHCAST_PARSE_H

#include "error.h"
#include "utils.h"

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <string>

namespace sphcast {

// A finite floating-point value of keyword `key` of command `cmd`; a clear ERROR otherwise.
// (std::stod would throw, and abort LAMMPS, on a value beyond the range of a double such as
// 1e400; strtod returns inf there, and 0 or a subnormal for an underflow like 1e-400, which
// the caller's range check then judges.)
inline double parse_number(LAMMPS_NS::Error *error, const std::string &cmd,
                           const std::string &key, const char *val)
{
  if (!LAMMPS_NS::utils::is_double(val))
    error->all(FLERR, "{}: {} value {} is not a number", cmd, key, val);
  const double x = std::strtod(val, nullptr);
  if (!std::isfinite(x))
    error->all(FLERR, "{}: {} value {} is beyond the range of a double", cmd, key, val);
  return x;
}

// An integer value of keyword `key` of command `cmd` within the range of an int; a clear
// ERROR otherwise (std::stoi would throw, and abort LAMMPS, beyond that range).
inline int parse_int(LAMMPS_NS::Error *error, const std::string &cmd, const std::string &key,
                     const char *val)
{
  if (!LAMMPS_NS::utils::is_integer(val))
    error->all(FLERR, "{}: {} {} is not an integer", cmd, key, val);
  errno = 0;
  const long long x = std::strtoll(val, nullptr, 10);
  if (errno == ERANGE || x < INT_MIN || x > INT_MAX)
    error->all(FLERR, "{}: {} {} is beyond the range of an int", cmd, key, val);
  return (int) x;
}

// A yes|no value of keyword `key` of command `cmd` as 1|0; a clear ERROR otherwise.
inline int parse_yes_no(LAMMPS_NS::Error *error, const std::string &cmd, const std::string &key,
                        const char *val)
{
  const std::string v = val;
  if (v == "yes") return 1;
  if (v != "no") error->all(FLERR, "{}: {} {} must be yes or no", cmd, key, val);
  return 0;
}

// A type range (I, *, I*, *J, I*J) within 1..ntypes; a clear ERROR otherwise. Parsed here,
// not with utils::bounds, which throws (and aborts LAMMPS) on a bound beyond the range of a
// long such as 1*99999999999999999999.
inline void parse_types(LAMMPS_NS::Error *error, const std::string &cmd, const char *str,
                        int ntypes, int &lo, int &hi)
{
  const std::string s(str);
  const auto star = s.find('*');
  const std::string a = star == std::string::npos ? s : s.substr(0, star);
  const std::string b = star == std::string::npos ? s : s.substr(star + 1);
  // a bound: empty (after a star: 1 or ntypes) or digits; more than 9 digits is out of range
  auto bound = [&](const std::string &t, int dflt, long long &v) {
    if (t.empty()) {
      v = dflt;
      return star != std::string::npos;
    }
    if (t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos) return false;
    v = std::stoll(t);
    return true;
  };
  long long l = -1, h = -1;
  const bool ok = bound(a, 1, l) && bound(b, ntypes, h);
  if (!ok || l < 1 || h > ntypes || l > h)
    error->all(FLERR, "{}: atom type {} is not a type or range within 1-{}", cmd, str, ntypes);
  lo = (int) l;
  hi = (int) h;
}

}    // namespace sphcast

#endif
