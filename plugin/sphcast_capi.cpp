/* ----------------------------------------------------------------------
   sphcast: a C ABI over the header-only physics, so that tests (ctypes) check the very
   kernels and EOS the pair style compiles. Not part of the LAMMPS plugin.
------------------------------------------------------------------------- */

#include "sphcast_kernels.h"
#include "sphcast_physics.h"

using namespace sphcast;

template <template <int> class K> static double kval(int dim, int deriv, double r, double h)
{
  if (dim == 1) {
    K<1> k;
    k.set_h(h);
    return deriv == 2 ? k.F(r) : (deriv ? k.dwdr(r) : k.w(r));
  }
  if (dim == 2) {
    K<2> k;
    k.set_h(h);
    return deriv == 2 ? k.F(r) : (deriv ? k.dwdr(r) : k.w(r));
  }
  K<3> k;
  k.set_h(h);
  return deriv == 2 ? k.F(r) : (deriv ? k.dwdr(r) : k.w(r));
}

extern "C" {

// kind: 0 cubic, 1 wendland; deriv: 0 W, 1 dW/dr, 2 (1/r) dW/dr as the pair loop uses it
double sphcast_kernel(int kind, int dim, int deriv, double r, double h)
{
  return kind == 1 ? kval<WendlandC2>(dim, deriv, r, h) : kval<CubicSpline>(dim, deriv, r, h);
}

double sphcast_tait_pressure(double rho, double rho0, double c0, double gamma, double pb)
{
  TaitEOS e{rho0, rho0 * c0 * c0 / gamma, gamma, pb};
  return e.pressure(rho);
}

double sphcast_tait_density(double p, double rho0, double c0, double gamma, double pb)
{
  TaitEOS e{rho0, rho0 * c0 * c0 / gamma, gamma, pb};
  return e.density(p);
}
}
