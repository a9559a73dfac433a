/* ----------------------------------------------------------------------
   fix wetbridge/impacts: every particle-particle contact onset with its impact speeds
   (wetbridge project; impact statistics of M. Wu, PhD thesis TU Graz 2017, 4.5.3, App. C).

   Syntax
     fix ID group wetbridge/impacts file PATH keyword value ...
       file PATH          onset log of each MPI rank: PATH.<rank> (text, one line per onset)
       append yes|no      append to existing logs (default no: overwrite), for resumed runs
       max_contacts n     contacts per particle that the fix can track (default 24, 1..256)

   A contact onset is a pair of particles of the group whose solid surfaces overlap at this
   step (|x_j - x_i| < R_i + R_j, the contact criterion of pair gran) and did not at the previous
   step. It is detected in post_force, where the positions are those of the new step and the
   velocities the half-step velocities that carried the pair into contact, before any contact
   force has acted on them. Logged per onset (columns of the file):
     step  t  tag_a  tag_b  v_n  v_t  R_a  R_b
   with a the smaller tag, n = (x_b - x_a)/|x_b - x_a|, the relative velocity of the contact
   points g = v_a - v_b + (R_a w_a + R_b w_b) x n, v_n = g.n (> 0: approaching) and
   v_t = |g - (g.n) n| (tangential speed at the contact point, rotation included).
   Contacts present when a run starts (setup) are recorded but not logged: their onset was
   logged by the previous run (a run continued by "run N pre no", or from a restart file written
   by a run with this fix, loses and doubles no onset) or is not known (the first run).

   MPI and ghosts: the fix uses (a copy of) pair gran's neighbour list. A pair is the business
   of the process that owns its smaller-tag atom; the pairs of an owned atom with larger-tag
   partners that touched at the last step are kept per atom (partner tags) and travel with the
   atom when it changes process (exchange), so each onset is logged once, however the pair is split over
   processes or periodic images. Requires newton off and communicate single vel yes (ghost
   velocities, as pair gran with history).

   Output: global vector f_ID[1] onsets logged (all ranks, since the fix was defined),
   f_ID[2] pairs in contact now.
------------------------------------------------------------------------- */
#include "fix_wetbridge_impacts.h"

#include <mpi.h>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

FixWetbridgeImpacts::FixWetbridgeImpacts(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), cap(24), npartner(NULL), partner(NULL), nmax(0), list(NULL), fp(NULL), nlogged(0) {
  if (!atom->radius_flag || !atom->omega_flag)
    error->all(FLERR, "fix wetbridge/impacts needs radius and omega per atom (atom_style granular/sphere)");
  if (!atom->tag_enable) error->all(FLERR, "fix wetbridge/impacts needs atom IDs (atom_modify id yes)");
  std::string path;
  bool append = false;
  for (int iarg = 3; iarg < narg; iarg += 2) {
    if (iarg + 1 >= narg) error->all(FLERR, "fix wetbridge/impacts: keyword without a value");
    if (strcmp(arg[iarg], "file") == 0) path = arg[iarg + 1];
    else if (strcmp(arg[iarg], "append") == 0) {
      if (strcmp(arg[iarg + 1], "yes") == 0) append = true;
      else if (strcmp(arg[iarg + 1], "no") == 0) append = false;
      else error->all(FLERR, "fix wetbridge/impacts: append must be yes or no");
    } else if (strcmp(arg[iarg], "max_contacts") == 0) {
      cap = atoi(arg[iarg + 1]);
      if (cap < 1 || cap > 256) error->all(FLERR, "fix wetbridge/impacts: max_contacts must be in [1, 256]");
    } else
      error->all(FLERR, "fix wetbridge/impacts: unknown keyword (file, append, max_contacts)");
  }
  if (path.empty()) error->all(FLERR, "fix wetbridge/impacts: keyword file PATH is required");
  const std::string name = path + "." + std::to_string(comm->me);
  fp = fopen(name.c_str(), append ? "a" : "w");
  if (!fp) error->one(FLERR, "fix wetbridge/impacts: cannot open the log file (PATH.<rank>)");
  if (!append || ftell(fp) == 0) fprintf(fp, "# step t tag_a tag_b v_n v_t R_a R_b\n");

  vector_flag = 1; size_vector = 2; global_freq = 1; extvector = 0;
  create_attribute = 1;
  grow_arrays(atom->nmax);
  atom->add_callback(0);
  atom->add_callback(1);
  for (int i = 0; i < atom->nlocal; ++i) set_arrays(i);
}

FixWetbridgeImpacts::~FixWetbridgeImpacts() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(npartner);
  memory->destroy(partner);
  if (fp) fclose(fp);
}

int FixWetbridgeImpacts::setmask() { return POST_FORCE; }

void FixWetbridgeImpacts::init() {
  if (force->newton_pair) error->all(FLERR, "fix wetbridge/impacts requires newton off");
  if (!comm->ghost_velocity) error->all(FLERR, "fix wetbridge/impacts requires communicate single vel yes");
  int irequest = neighbor->request(this);
  neighbor->requests[irequest]->pair = 0;
  neighbor->requests[irequest]->fix = 1;
  neighbor->requests[irequest]->half = 0;
  neighbor->requests[irequest]->gran = 1;   // same as pair gran's list: a copy, no extra build
}

void FixWetbridgeImpacts::init_list(int, NeighList *ptr) { list = ptr; }

void FixWetbridgeImpacts::setup(int) {
  detect(false);   // contacts at the start of a run: recorded, not logged
  fflush(fp);
}

void FixWetbridgeImpacts::post_force(int) { detect(true); }

void FixWetbridgeImpacts::post_run() { fflush(fp); }

static inline bool has(const int *p, int n, int t) {
  for (int k = 0; k < n; ++k)
    if (p[k] == t) return true;
  return false;
}

void FixWetbridgeImpacts::detect(bool log) {
  const int nlocal = atom->nlocal;
  const int *tag = atom->tag;
  const int *mask = atom->mask;
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  const double *radius = atom->radius;
  nnew.assign(nlocal, 0);
  if (pnew.size() < (size_t)nlocal * cap) pnew.resize((size_t)nlocal * cap);
  const double t = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  for (int ii = 0; ii < list->inum; ++ii) {
    const int i = list->ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    const double xi = x[i][0], yi = x[i][1], zi = x[i][2], ri = radius[i];
    for (int jj = 0; jj < jnum; ++jj) {
      // most entries do not touch: the distance test first, on data already at hand
      const int j = jlist[jj] & NEIGHMASK;
      double dx = x[j][0] - xi, dy = x[j][1] - yi, dz = x[j][2] - zi;
      const double rsq = dx * dx + dy * dy + dz * dz, radsum = ri + radius[j];
      if (rsq >= radsum * radsum) continue;
      if (!(mask[j] & groupbit) || tag[i] == tag[j]) continue;
      const bool ia = tag[i] < tag[j];
      const int a = ia ? i : j, b = ia ? j : i;
      if (a >= nlocal) continue;   // the owner of the smaller-tag atom does this pair
      if (!ia) { dx = -dx; dy = -dy; dz = -dz; }   // x_b - x_a
      int *pa = &pnew[(size_t)a * cap];
      if (has(pa, nnew[a], tag[b])) continue;   // another image of the same partner
      if (nnew[a] == cap) error->one(FLERR, "fix wetbridge/impacts: more contacts on a particle than max_contacts");
      pa[nnew[a]++] = tag[b];
      if (!log || has(partner[a], npartner[a], tag[b])) continue;
      // onset: relative velocity of the contact points, normal a -> b
      const double r = sqrt(rsq), nx = dx / r, ny = dy / r, nz = dz / r;
      const double wx = radius[a] * omega[a][0] + radius[b] * omega[b][0];
      const double wy = radius[a] * omega[a][1] + radius[b] * omega[b][1];
      const double wz = radius[a] * omega[a][2] + radius[b] * omega[b][2];
      const double gx = v[a][0] - v[b][0] + (wy * nz - wz * ny);
      const double gy = v[a][1] - v[b][1] + (wz * nx - wx * nz);
      const double gz = v[a][2] - v[b][2] + (wx * ny - wy * nx);
      const double vn = gx * nx + gy * ny + gz * nz;
      const double tx = gx - vn * nx, ty = gy - vn * ny, tz = gz - vn * nz;
      const double vt = sqrt(tx * tx + ty * ty + tz * tz);
      fprintf(fp, BIGINT_FORMAT " %.17g %d %d %.17g %.17g %.17g %.17g\n", update->ntimestep, t, tag[a], tag[b], vn, vt,
              radius[a], radius[b]);
      ++nlogged;
    }
  }
  for (int i = 0; i < nlocal; ++i) {
    npartner[i] = nnew[i];
    memcpy(partner[i], &pnew[(size_t)i * cap], nnew[i] * sizeof(int));
  }
}

/* ---------------------------------------------------------------- per-atom state */
void FixWetbridgeImpacts::grow_arrays(int nmax_new) {
  memory->grow(npartner, nmax_new, "wetbridge/impacts:npartner");
  memory->grow(partner, nmax_new, cap, "wetbridge/impacts:partner");
  for (int i = nmax; i < nmax_new; ++i) npartner[i] = 0;
  nmax = nmax_new;
}

void FixWetbridgeImpacts::copy_arrays(int i, int j, int) {
  npartner[j] = npartner[i];
  memcpy(partner[j], partner[i], npartner[i] * sizeof(int));
}

void FixWetbridgeImpacts::set_arrays(int i) { npartner[i] = 0; }

int FixWetbridgeImpacts::pack_exchange(int i, double *buf) {
  buf[0] = npartner[i];
  for (int k = 0; k < npartner[i]; ++k) buf[1 + k] = partner[i][k];
  return 1 + npartner[i];
}

int FixWetbridgeImpacts::unpack_exchange(int nlocal, double *buf) {
  npartner[nlocal] = static_cast<int>(buf[0]);
  for (int k = 0; k < npartner[nlocal]; ++k) partner[nlocal][k] = static_cast<int>(buf[1 + k]);
  return 1 + npartner[nlocal];
}

double FixWetbridgeImpacts::compute_vector(int n) {
  double loc = 0.0, all = 0.0;
  if (n == 0) loc = (double)nlogged;
  else if (n == 1)
    for (int i = 0; i < atom->nlocal; ++i) loc += npartner[i];
  MPI_Allreduce(&loc, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

double FixWetbridgeImpacts::memory_usage() {
  return (double)nmax * (sizeof(int) * (1 + cap)) + (double)pnew.capacity() * sizeof(int);
}
