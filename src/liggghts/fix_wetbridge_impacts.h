/* fix wetbridge/impacts: log of particle-particle contact onsets (impact speeds, App. C of
   M. Wu, PhD thesis TU Graz 2017; see fix_wetbridge_impacts.cpp for the syntax). */
#ifndef WETBRIDGE_FIX_WETBRIDGE_IMPACTS_H
#define WETBRIDGE_FIX_WETBRIDGE_IMPACTS_H

#include <cstdio>
#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

class FixWetbridgeImpacts : public Fix {
 public:
  FixWetbridgeImpacts(class LAMMPS *, int, char **);
  ~FixWetbridgeImpacts();
  int setmask();
  void init();
  void init_list(int, class NeighList *);
  void setup(int);
  void post_force(int);
  void post_run();

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);

  double compute_vector(int);
  double memory_usage();

 private:
  int cap;                    // contacts per atom (max_contacts)
  int *npartner;              // per owned atom: partners in contact at the last step
  int **partner;              //   their tags (partners with a larger tag only)
  int nmax;
  std::vector<int> nnew, pnew;   // this step's contacts (scratch, nlocal x cap)
  class NeighList *list;
  FILE *fp;
  bigint nlogged;             // onsets written on this rank (since the fix was defined)
  void detect(bool log);
};

}  // namespace LAMMPS_NS

#endif
