/* -*- c++ -*- ----------------------------------------------------------
   sphcast: SPH smoothing kernels, header-only, no LAMMPS includes.

   Both kernels have compact support 2h and are normalised for the dimension DIM
   (1, 2 or 3) chosen at compile time, so the pair loop never tests the dimension.
   q = r / h.

   Cubic B-spline (Monaghan & Lattanzio 1985, A&A 149:135):
     W = s_d / h^d * { 1 - 3/2 q^2 + 3/4 q^3     0 <= q < 1
                     { 1/4 (2 - q)^3             1 <= q < 2
     s_1 = 2/3, s_2 = 10/(7 pi), s_3 = 1/pi.
   Wendland C2 (Wendland 1995, Adv. Comput. Math. 4:389; support 2h as in Dehnen & Aly 2012):
     W = a_d / h^d * (1 - q/2)^4 (2 q + 1),      0 <= q < 2
     a_1 = 5/8 (the 1D C2 form (1-q/2)^3 (1.5q+1) is used there), a_2 = 7/(4 pi), a_3 = 21/(16 pi).
------------------------------------------------------------------------- */

#ifndef SPHCAST_KERNELS_H
#define SPHCAST_KERNELS_H

#include <cmath>

namespace sphcast {

constexpr double PI = 3.14159265358979323846;

template <int DIM> constexpr double ipow_h(double ih)
{
  return DIM == 1 ? ih : (DIM == 2 ? ih * ih : ih * ih * ih);
}

// Each kernel: precompute with h once (set_h), then w(r) and dwdr(r) are branch-light.
template <int DIM> struct CubicSpline {
  static constexpr const char *name = "cubic";
  static constexpr int dim = DIM;
  double ih = 0.0, norm = 0.0, dnorm = 0.0;
  void set_h(double h)
  {
    ih = 1.0 / h;
    const double s = DIM == 1 ? 2.0 / 3.0 : (DIM == 2 ? 10.0 / (7.0 * PI) : 1.0 / PI);
    norm = s * ipow_h<DIM>(ih);
    dnorm = norm * ih;
  }
  // both pieces are evaluated and one is selected, so that the pair loop vectorises
  double w(double r) const
  {
    const double q = r * ih;
    const double t = 2.0 - q;
    const double inner = norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    const double outer = norm * 0.25 * t * t * t;
    return q < 1.0 ? inner : (q < 2.0 ? outer : 0.0);
  }
  // dW/dr (<= 0)
  double dwdr(double r) const
  {
    const double q = r * ih;
    if (q < 1.0) return dnorm * (-3.0 * q + 2.25 * q * q);
    if (q < 2.0) {
      const double t = 2.0 - q;
      return -dnorm * 0.75 * t * t;
    }
    return 0.0;
  }
  // (1/r) dW/dr, for r > 0 inside the support (the pair loop's F)
  double F(double r) const
  {
    const double q = r * ih;
    const double t = 2.0 - q;
    const double inner = dnorm * ih * (-3.0 + 2.25 * q);
    const double outer = -dnorm * 0.75 * t * t / r;    // not used (inf) at r = 0
    return q < 1.0 ? inner : outer;
  }
};

template <int DIM> struct WendlandC2 {
  static constexpr const char *name = "wendland";
  static constexpr int dim = DIM;
  double ih = 0.0, norm = 0.0, dnorm = 0.0;
  void set_h(double h)
  {
    ih = 1.0 / h;
    const double a = DIM == 1 ? 0.625 : (DIM == 2 ? 7.0 / (4.0 * PI) : 21.0 / (16.0 * PI));
    norm = a * ipow_h<DIM>(ih);
    dnorm = norm * ih;
  }
  double w(double r) const
  {
    const double q = r * ih;
    const double t = 1.0 - 0.5 * q;
    double v;
    if constexpr (DIM == 1) v = norm * t * t * t * (1.5 * q + 1.0);
    else {
      const double t2 = t * t;
      v = norm * t2 * t2 * (2.0 * q + 1.0);
    }
    return q >= 2.0 ? 0.0 : v;    // a select, so that the pair loop vectorises
  }
  double dwdr(double r) const
  {
    const double q = r * ih;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    if constexpr (DIM == 1) return -dnorm * 3.0 * t * t * q;    // d/dq[t^3(1.5q+1)] = -3 q t^2
    else return -dnorm * 5.0 * t * t * t * q;                   // d/dq[t^4(2q+1)] = -5 q t^3
  }
  // (1/r) dW/dr without a division, for r inside the support
  double F(double r) const
  {
    const double t = 1.0 - 0.5 * r * ih;
    if constexpr (DIM == 1) return -dnorm * ih * 3.0 * t * t;
    else return -dnorm * ih * 5.0 * t * t * t;
  }
};

enum class KernelKind { CUBIC = 0, WENDLAND = 1 };

// The gradient's normalisation on the simple cubic lattice of spacing dx,
//   N = -(1/dim) sum_{n != 0} dx^dim r_n dW/dr(r_n),   r_n = |n| dx,
// the trace of sum_j V_j x_ij (x) grad_i W_ij over dim: 1 for a gradient exact on linear
// fields. N - 1 is the relative error of the pressure gradient and of div v in the bulk.
template <class Kernel> double gradient_normalisation(double h, double dx)
{
  Kernel W;
  W.set_h(h);
  const int n = static_cast<int>(std::ceil(2.0 * h / dx));
  const int nz = Kernel::dim == 3 ? n : 0;
  double s = 0.0;
  for (int i = -n; i <= n; i++)
    for (int j = -n; j <= n; j++)
      for (int k = -nz; k <= nz; k++) {
        const double r = dx * std::sqrt(double(i * i + j * j + k * k));
        if (r > 0.0 && r < 2.0 * h) s += r * W.dwdr(r);
      }
  return -s * (Kernel::dim == 3 ? dx * dx * dx : dx * dx) / Kernel::dim;
}

// The one kernel switch: calls f with a default-constructed kernel of (kind, dim) (2 or 3)
// and returns what f returns (the same type for every kernel).
template <class F> decltype(auto) with_kernel(KernelKind kind, int dim, F &&f)
{
  if (kind == KernelKind::WENDLAND) {
    if (dim == 3) return f(WendlandC2<3>{});
    return f(WendlandC2<2>{});
  }
  if (dim == 3) return f(CubicSpline<3>{});
  return f(CubicSpline<2>{});
}

}    // namespace sphcast

#endif
