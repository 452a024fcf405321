/* -*- c++ -*- ----------------------------------------------------------
   sphcast: what the sphcast styles read of one another, as typed views. pair sphcast reads
   the wall and the shifting through these interfaces (no include of a fix's header, no
   extract() strings); the fixes read the pair's model through PairSPHCast::model().
------------------------------------------------------------------------- */

#ifndef SPHCAST_VIEWS_H
#define SPHCAST_VIEWS_H

#include <vector>

namespace sphcast {

// fix sphcast/wall, as pair sphcast sees it
struct WallView {
  int model;       // 0 paper, 1 adami
  int noslip;      // adami: the no-slip velocity vtilde in the viscous term
  int approach;    // paper: continuity only while approaching
  int tension;     // the fluid's tension enters the fluid-wall pressure term
  const double *const *normal;    // per atom (owned + ghost), into the fluid
  const double *const *vtilde;    // per atom (owned + ghost)
};

class WallSource {
 public:
  // the settings and this step's per-atom arrays (their storage may move between steps)
  virtual WallView wall_view() const = 0;
  // the atoms the pair packs: every fluid atom and the wall atoms with a fluid pair
  // (nullptr: all)
  virtual const std::vector<int> *pair_atoms() const = 0;

 protected:
  ~WallSource() = default;    // never deleted through the view (the fix owns itself)
};

// fix sphcast/integrate's particle shifting, as pair sphcast sees it
struct ShiftView {
  bool on;
  const double *dx;    // the particle spacing of the shift's anti-clumping weight (set in init)
};

class ShiftSource {
 public:
  virtual ShiftView shift_view() const = 0;

 protected:
  ~ShiftSource() = default;
};

}    // namespace sphcast

#endif
