/* -*- c++ -*- ----------------------------------------------------------
   sphcast: small per-group helpers shared by the fixes.
------------------------------------------------------------------------- */

#ifndef SPHCAST_GROUP_H
#define SPHCAST_GROUP_H

#include "atom.h"

#include <cmath>
#include <mpi.h>

namespace sphcast {

// Mean particle spacing (m / rho0)^(1/dim) over the atoms in groupbit (all ranks);
// `fallback` when the group is empty. rho0 is the per-type reference density.
inline double mean_spacing(LAMMPS_NS::Atom *atom, int groupbit, const double *rho0, int dim,
                           MPI_Comm world, double fallback)
{
  const int *type = atom->type;
  const int *mask = atom->mask;
  double loc[2] = {0.0, 0.0}, glob[2];
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit) {
      const double m = atom->rmass ? atom->rmass[i] : atom->mass[type[i]];
      loc[0] += std::pow(m / rho0[type[i]], 1.0 / dim);
      loc[1] += 1.0;
    }
  MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_SUM, world);
  return glob[1] > 0.0 ? glob[0] / glob[1] : fallback;
}

}    // namespace sphcast

#endif
