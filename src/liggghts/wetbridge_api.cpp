/* Registration of fix wet/bridge in a running LIGGGHTS 3.8 instance, and C entry points
   for Python (ctypes): the fix's per-atom liquid, global totals, and the physics kernels
   (for the shared C++/Python test vectors).

   Modify::fix_map is private in LIGGGHTS 3.8 and the Debian library cannot be rebuilt;
   an explicit template instantiation may name a private member, so a member pointer to
   fix_map is taken there and handed out through a friend function. */
#include <map>
#include <string>
#include <cstring>
#include <mpi.h>

#include "lammps.h"
#include "modify.h"
#include "fix.h"
#include "fix_wet_bridge.h"
#include "fix_wetbridge_impacts.h"
#include "wet_bridge_kernels.h"
#include "fix_wetbridge_gas.h"
#include "cfd_kernels.h"

using namespace LAMMPS_NS;

namespace {
typedef Fix *(*Creator)(LAMMPS *, int, char **);
typedef std::map<std::string, Creator> *Modify::*FixMapPtr;

struct FixMapTag { friend FixMapPtr fix_map_member(FixMapTag); };
template <FixMapPtr P> struct Steal { friend FixMapPtr fix_map_member(FixMapTag) { return P; } };
template struct Steal<&Modify::fix_map>;
FixMapPtr fix_map_member(FixMapTag);

Fix *create_wet_bridge(LAMMPS *lmp, int narg, char **arg) { return new FixWetBridge(lmp, narg, arg); }
Fix *create_wetbridge_gas(LAMMPS *lmp, int narg, char **arg) { return new FixWetbridgeGas(lmp, narg, arg); }

FixWetbridgeGas *find_gas(void *ptr, const char *id) {
  LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
  int ifix = lmp->modify->find_fix(id);
  if (ifix < 0) return NULL;
  return dynamic_cast<FixWetbridgeGas *>(lmp->modify->fix[ifix]);
}
Fix *create_impacts(LAMMPS *lmp, int narg, char **arg) { return new FixWetbridgeImpacts(lmp, narg, arg); }

FixWetBridge *find_fix(void *ptr, const char *id) {
  LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
  int ifix = lmp->modify->find_fix(id);
  if (ifix < 0) return NULL;
  return dynamic_cast<FixWetBridge *>(lmp->modify->fix[ifix]);
}
}  // namespace

extern "C" {

/* register "wet/bridge" and "wetbridge/impacts" with the LAMMPS instance from lammps_open(_no_mpi); returns 0 */
int wetbridge_register(void *ptr) {
  LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
  std::map<std::string, Creator> *map = lmp->modify->*fix_map_member(FixMapTag());
  (*map)["wet/bridge"] = &create_wet_bridge;
  (*map)["wetbridge/gas"] = &create_wetbridge_gas;
  (*map)["wetbridge/impacts"] = &create_impacts;
  return 0;
}

/* surface liquid of the owned atoms (length nlocal); writable: scatter initial liquid */
double *wetbridge_liquid(void *ptr, const char *id) {
  FixWetBridge *f = find_fix(ptr, id);
  return f ? f->liquid_for_write() : NULL;
}

/* global totals (collective): surface liquid, bridge liquid, bridges, formed, ruptured, lost */
int wetbridge_totals(void *ptr, const char *id, double *out6) {
  FixWetBridge *f = find_fix(ptr, id);
  if (!f) return -1;
  f->totals(out6);
  return 0;
}

/* fix wetbridge/gas: grid size, lower corner and cell size; 0, or -1 if no such fix */
int wetbridge_gas_grid(void *ptr, const char *id, int *n3, double *lo3, double *h3) {
  FixWetbridgeGas *f = find_gas(ptr, id);
  if (!f) return -1;
  n3[0] = f->nx; n3[1] = f->ny; n3[2] = f->nz;
  for (int d = 0; d < 3; ++d) { lo3[d] = f->lo[d]; h3[d] = f->h[d]; }
  return 0;
}

/* fix wetbridge/gas: a replicated grid field ("eps", "ux", "uy", "uz", "p"), NX*NY*NZ values,
   x fastest; NULL if unknown */
double *wetbridge_gas_field(void *ptr, const char *id, const char *name) {
  FixWetbridgeGas *f = find_gas(ptr, id);
  return f ? f->field(name) : NULL;
}

/* fix wetbridge/gas: write the gas field as legacy VTK now (call on every rank; rank 0 writes) */
int wetbridge_gas_write_vtk(void *ptr, const char *id, const char *path) {
  FixWetbridgeGas *f = find_gas(ptr, id);
  if (!f) return -1;
  int me = 0;
  MPI_Comm_rank(static_cast<LAMMPS *>(ptr)->world, &me);
  if (me == 0) f->write_vtk(path);
  return 0;
}

/* drag kernel: Beetstra F(phi, Re) (cfd_kernels.h) */
double wetbridge_k_beetstra(double phi, double Re) { return wetbridge::beetstra_F(phi, Re); }
/* the same, n points through the fix's batched path (two per SSE2 operation, libmvec) */
void wetbridge_k_beetstra_batch(int n, const double *phi, const double *Re, double *F) {
  wetbridge::beetstra_F_batch(n, phi, Re, F);
}

/* this rank's bridges (tag_i < tag_j) and their volumes; returns the count (see bridge_pairs) */
int wetbridge_bridge_pairs(void *ptr, const char *id, int *tags2, double *vol, int max) {
  FixWetBridge *f = find_fix(ptr, id);
  return f ? f->bridge_pairs(tags2, vol, max) : -1;
}

/* kernels, one point each (see wet_bridge_kernels.h) */
double wetbridge_k_rupture_distance(double V, double theta) { return wetbridge::rupture_distance(V, theta); }
double wetbridge_k_mikami(double V, double D, double R, double sigma, double theta) {
  return wetbridge::mikami_force(V, D, R, sigma, theta);
}
double wetbridge_k_pitois(double V, double D, double R, double mu, double vn, double heps) {
  return wetbridge::pitois_force(V, D, R, mu, vn, heps);
}
double wetbridge_k_shi_mccarthy(double Li, double Lj, double Ri, double Rj) {
  double ci, cj;
  wetbridge::shi_mccarthy(Li, Lj, Ri, Rj, ci, cj);
  return ci + cj;
}
void wetbridge_k_filling_step(double L1, double L2, double V, double a1, double a2, double phi1,
                              double phi2, double dtp, double *out3) {
  wetbridge::filling_step(L1, L2, V, a1, a2, phi1, phi2, dtp, out3[0], out3[1], out3[2]);
}
/* closure: c[0] = poly (0/1), c[1..] the constants in the order of closure_keys.def */
static wetbridge::Closure closure_from(const double *c) {
  wetbridge::Closure k;
  k.poly = c[0] != 0.0;
  int n = 0;
  const wetbridge::ClosureKey *keys = wetbridge::closure_keys(n);
  for (int q = 0; q < n; ++q) k.*(keys[q].member) = c[1 + q];
  return k;
}
double wetbridge_k_stage1(const double *c, double h0p, double Sp, double Rr) {
  return wetbridge::stage1_volume(closure_from(c), h0p, Sp, Rr);
}
void wetbridge_k_mobilities(const double *c, double h1p, double h2p, double Sp, double Rr, double *out2) {
  wetbridge::mobilities(closure_from(c), h1p, h2p, Sp, Rr, out2[0], out2[1]);
}

}  // extern "C"
