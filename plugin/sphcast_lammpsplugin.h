/* -*- c++ -*- ----------------------------------------------------------
   The LAMMPS plugin ABI (src/PLUGIN/lammpsplugin.h is not shipped with the PyPI wheel).
   Declared here from the documented struct; it must match LAMMPS' layout exactly.
------------------------------------------------------------------------- */

#ifndef SPHCAST_LAMMPSPLUGIN_H
#define SPHCAST_LAMMPSPLUGIN_H

extern "C" {
typedef void *(lammpsplugin_factory1) (void *);
typedef void *(lammpsplugin_factory2) (void *, int, char **);

typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
typedef void (*lammpsplugin_initfunc)(void *, void *, void *);

void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

#endif
