/* -*- c++ -*- ----------------------------------------------------------
   sphcast: argument parsing that names the command and the offending word in every error.
------------------------------------------------------------------------- */

#ifndef SPHCAST_PARSE_H
#define SPHCAST_PARSE_H

#include "error.h"
#include "utils.h"

#include <string>

namespace sphcast {

// A floating-point value of keyword `key` of command `cmd`; a clear ERROR otherwise.
inline double parse_number(LAMMPS_NS::Error *error, const std::string &cmd,
                           const std::string &key, const char *val)
{
  if (!LAMMPS_NS::utils::is_double(val))
    error->all(FLERR, "{}: {} value {} is not a number", cmd, key, val);
  return std::stod(val);
}

// A type range (I, *, I*, *J, I*J) within 1..ntypes; a clear ERROR otherwise.
inline void parse_types(LAMMPS_NS::Error *error, const std::string &cmd, const char *str,
                        int ntypes, int &lo, int &hi)
{
  lo = hi = -1;
  LAMMPS_NS::utils::bounds(FLERR, str, 1, ntypes, lo, hi, nullptr);
  if (lo < 1 || hi > ntypes || lo > hi)
    error->all(FLERR, "{}: atom type {} is not a type or range within 1-{}", cmd, str, ntypes);
}

}    // namespace sphcast

#endif
