/* ----------------------------------------------------------------------
   sphcast: compute sphcast/probe

   Gauges by kernel interpolation over the fluid (the compute group, without the particles
   of fix sphcast/wall), with Shepard's normalisation S = sum_j V_j W(x - x_j), V_j = m_j/rho_j:
     point   f(x) = sum_j V_j f_j W(x - x_j) / S   for f = p - pb, vx, vy, vz, rho
     level   along a line from x0 in +axis, sampled every ds: the distance from x0 to the
             last sample with S >= 1/2 (linear between samples), the free surface where the
             fluid fills half a kernel
   See docs/compute_sphcast_probe.md.
------------------------------------------------------------------------- */

#include "compute_sphcast_probe.h"

#include "pair_sphcast.h"
#include "sphcast_kernels.h"
#include "sphcast_parse.h"
#include "sphcast_physics.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "update.h"

#include <cmath>
#include <string>

using namespace LAMMPS_NS;
using namespace sphcast;

static const char *CMD = "compute sphcast/probe";

/* ----------------------------------------------------------------------
   compute ID group sphcast/probe [point X Y Z]... [level X Y Z AXIS L]... [spacing DS]
------------------------------------------------------------------------- */

ComputeSPHCastProbe::ComputeSPHCastProbe(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), spacing(0.0), h(0.0), pair(nullptr)
{
  if (!atom->rho_flag) error->all(FLERR, "{} requires atom_style sph (rho)", CMD);
  int iarg = 3;
  auto need = [&](const std::string &key, int n, const char *what) {
    if (iarg + n >= narg)
      error->all(FLERR, "{}: {} needs {} ({} {})", CMD, key, what, key, what);
  };
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "point") {
      need(key, 3, "X Y Z");
      std::array<double, 3> p;
      for (int d = 0; d < 3; d++)
        p[d] = parse_number(error, CMD, "point " + std::string("XYZ").substr(d, 1),
                            arg[iarg + 1 + d]);
      points.push_back(p);
      iarg += 4;
    } else if (key == "level") {
      need(key, 5, "X Y Z AXIS L");
      Level l;
      for (int d = 0; d < 3; d++)
        l.x0[d] = parse_number(error, CMD, "level " + std::string("XYZ").substr(d, 1),
                               arg[iarg + 1 + d]);
      const std::string ax = arg[iarg + 4];
      if (ax == "x") l.axis = 0;
      else if (ax == "y") l.axis = 1;
      else if (ax == "z") l.axis = 2;
      else error->all(FLERR, "{}: level AXIS {} must be x, y or z", CMD, ax);
      if (l.axis == 2 && domain->dimension == 2)
        error->all(FLERR, "{}: level AXIS z in a 2D simulation (use x or y)", CMD);
      l.length = parse_number(error, CMD, "level L", arg[iarg + 5]);
      if (!(l.length > 0.0)) error->all(FLERR, "{}: level L {} must be > 0", CMD, arg[iarg + 5]);
      levels.push_back(l);
      iarg += 6;
    } else if (key == "spacing") {
      need(key, 1, "DS");
      spacing = parse_number(error, CMD, "spacing", arg[iarg + 1]);
      if (!(spacing > 0.0)) error->all(FLERR, "{}: spacing {} must be > 0", CMD, arg[iarg + 1]);
      iarg += 2;
    } else
      error->all(FLERR, "{}: unknown keyword {} (point, level or spacing)", CMD, key);
  }
  if (points.empty() && levels.empty())
    error->all(FLERR, "{}: no gauge (give point X Y Z or level X Y Z AXIS L)", CMD);

  if (!points.empty()) {
    array_flag = 1;
    size_array_rows = (int) points.size();
    size_array_cols = NCOL;
    extarray = 0;
    memory->create(array, size_array_rows, NCOL, "sphcast/probe:array");
  }
  if (!levels.empty()) {
    vector_flag = 1;
    size_vector = (int) levels.size();
    extvector = 0;
    vector = new double[levels.size()];
  }
}

ComputeSPHCastProbe::~ComputeSPHCastProbe()
{
  memory->destroy(array);
  delete[] vector;
}

/* ---------------------------------------------------------------------- */

void ComputeSPHCastProbe::init()
{
  pair = dynamic_cast<PairSPHCast *>(force->pair_match("^sphcast", 0));
  if (!pair) error->all(FLERR, "{} requires pair_style sphcast", CMD);
  h = pair->model().h;
  if (!(h > 0.0)) error->all(FLERR, "{}: pair sphcast has no h yet", CMD);
}

/* ----------------------------------------------------------------------
   the fluid particles the gauges read: owned, in the group, not wall particles
------------------------------------------------------------------------- */

static int wall_bit(Modify *modify)
{
  int bit = 0;
  for (auto &f : modify->get_fix_by_style("^sphcast/wall")) bit |= f->groupbit;
  return bit;
}

/* ---------------------------------------------------------------------- */

void ComputeSPHCastProbe::compute_array()
{
  invoked_array = update->ntimestep;
  evaluate_points();
}

void ComputeSPHCastProbe::compute_vector()
{
  invoked_vector = update->ntimestep;
  evaluate_levels();
}

void ComputeSPHCastProbe::evaluate_points()
{
  const PairSPHCast::Model m = pair->model();
  const int dim = domain->dimension;
  const int np = (int) points.size();
  buf.assign(np * NCOL, 0.0);
  double **x = atom->x, **v = atom->v;
  const double *rho = atom->rho, *rmass = atom->rmass, *mass = atom->mass;
  const int *type = atom->type, *mask = atom->mask;
  const int wbit = wall_bit(modify);
  const double cutsq = 4.0 * h * h;
  with_kernel(m.kernel, dim, [&](auto kern) {
    kern.set_h(h);
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit) || (mask[i] & wbit)) continue;
      const int t = type[i];
      const double mi = rmass ? rmass[i] : mass[t];
      const double Vi = mi / rho[i];
      const double pi = TaitEOS{m.rho0[t], m.B[t], m.gamma, m.pb}.pressure(rho[i]) - m.pb;
      for (int k = 0; k < np; k++) {
        double d[3] = {x[i][0] - points[k][0], x[i][1] - points[k][1],
                       dim == 3 ? x[i][2] - points[k][2] : 0.0};
        domain->minimum_image(FLERR, d);
        const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if (rsq >= cutsq) continue;
        const double w = Vi * kern.w(std::sqrt(rsq));
        double *b = &buf[k * NCOL];
        b[0] += w * pi;
        b[1] += w * v[i][0];
        b[2] += w * v[i][1];
        b[3] += w * v[i][2];
        b[4] += w * rho[i];
        b[5] += w;
      }
    }
  });
  sums.resize(buf.size());
  MPI_Allreduce(buf.data(), sums.data(), (int) buf.size(), MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < np; k++) {
    const double *s = &sums[k * NCOL];
    const double S = s[5];
    for (int c = 0; c < 5; c++) array[k][c] = S > 0.0 ? s[c] / S : 0.0;
    array[k][5] = S;
  }
}

void ComputeSPHCastProbe::evaluate_levels()
{
  const PairSPHCast::Model m = pair->model();
  const int dim = domain->dimension;
  const double ds = spacing > 0.0 ? spacing : 0.2 * h;
  const double cut = 2.0 * h;
  std::vector<int> first(levels.size() + 1, 0);
  for (size_t l = 0; l < levels.size(); l++)
    first[l + 1] = first[l] + (int) std::floor(levels[l].length / ds) + 1;
  buf.assign(first.back(), 0.0);
  double **x = atom->x;
  const double *rho = atom->rho, *rmass = atom->rmass, *mass = atom->mass;
  const int *type = atom->type, *mask = atom->mask;
  const int wbit = wall_bit(modify);
  with_kernel(m.kernel, dim, [&](auto kern) {
    kern.set_h(h);
    for (int i = 0; i < atom->nlocal; i++) {
      if (!(mask[i] & groupbit) || (mask[i] & wbit)) continue;
      const double Vi = (rmass ? rmass[i] : mass[type[i]]) / rho[i];
      for (size_t l = 0; l < levels.size(); l++) {
        const Level &L = levels[l];
        double d[3] = {x[i][0] - L.x0[0], x[i][1] - L.x0[1],
                       dim == 3 ? x[i][2] - L.x0[2] : 0.0};
        domain->minimum_image(FLERR, d);
        const double a = d[L.axis];
        const double perp = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - a * a;
        if (perp >= cut * cut) continue;
        const int n = first[l + 1] - first[l];
        const int k0 = std::max(0, (int) std::ceil((a - cut) / ds));
        const int k1 = std::min(n - 1, (int) std::floor((a + cut) / ds));
        for (int k = k0; k <= k1; k++) {
          const double s = k * ds - a;
          const double rsq = perp + s * s;
          if (rsq < cut * cut) buf[first[l] + k] += Vi * kern.w(std::sqrt(rsq));
        }
      }
    }
  });
  sums.resize(buf.size());
  MPI_Allreduce(buf.data(), sums.data(), (int) buf.size(), MPI_DOUBLE, MPI_SUM, world);
  for (size_t l = 0; l < levels.size(); l++) {
    const double *S = &sums[first[l]];
    const int n = first[l + 1] - first[l];
    int top = -1;
    for (int k = n - 1; k >= 0; k--)
      if (S[k] >= 0.5) {
        top = k;
        break;
      }
    if (top < 0) vector[l] = 0.0;                      // dry
    else if (top == n - 1) vector[l] = top * ds;       // the line's end is wet
    else vector[l] = (top + (S[top] - 0.5) / (S[top] - S[top + 1])) * ds;
  }
}

/* ---------------------------------------------------------------------- */

double ComputeSPHCastProbe::memory_usage()
{
  return (double) (points.size() * NCOL + levels.size() + buf.capacity() + sums.capacity()) *
      sizeof(double);
}
