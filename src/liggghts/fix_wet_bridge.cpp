/* ----------------------------------------------------------------------
   fix wet/bridge: liquid bridges between wet particles inside LIGGGHTS 3.8, models A, B, C of
   M. Wu, PhD thesis TU Graz 2017, ch. 6, App. D, E. Syntax, keywords, defaults, output and
   restrictions: docs/fix_wet_bridge.md; physics: docs/physics.md §5-§7, §9.

   This file is the machinery every model shares: the pair entries filtered from pair gran's
   list at each neighbour build (build_pairs), the per-atom bridge records and their write-back
   from the entries (sync_records), the step-start state per atom (Hot) and its forward
   communication, exchange and restart. The models themselves (formation volume, evolution,
   rupture, force, record layout) are the policy structs of wet_bridge_models.h; the per-step
   pair loop step_pairs<M> is instantiated once per model.
------------------------------------------------------------------------- */
#include "fix_wet_bridge.h"

#include <string>
#include <mpi.h>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <cstdint>
#include <sys/mman.h>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "update.h"

// wet_bridge_simd.cpp (compiled with AVX2, called only where the CPU has it)
void wetbridge_batch_forces_avx2(int n, const double *V, const double *D, const double *R, const double *vn,
                                 double sigma, double theta, double mu, double roughness,
                                 bool capillary, bool viscous, double *F);

using namespace LAMMPS_NS;
using namespace FixConst;
namespace wb = wetbridge;

static bool yesno(const char *s, Error *error) {
  if (strcmp(s, "yes") == 0) return true;
  if (strcmp(s, "no") == 0) return false;
  error->all(FLERR, "fix wet/bridge: expected yes or no");
  return false;
}

FixWetBridge::FixWetBridge(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg),
      liquid(NULL), ops(NULL), nb(0), maxb(8), sigma(0.0), mu(0.0), theta(0.0),
      roughness(0.05), cutoff_factor(-1.0), form_gap(0.0), capillary(true), viscous(true),
      film_all(-1.0), nbridge(NULL), rec(NULL), recblk(NULL), btag(NULL), out(NULL),
      touched(NULL), hot(NULL), moved(true), nmax(0), ncomm_max(0), list(NULL), es(NULL), es_cap(0), stale(false), pairs_ncalls(-1),
      nfbuf(0), simd(true), nformed(0), nruptured(0), nlost(0), last_vector_step(-1) {
  memset(&clo, 0, sizeof clo);
  nchanged = 0;
  own_ghosts = false;
  if (!atom->radius_flag) error->all(FLERR, "fix wet/bridge requires atom_style granular (radius)");
  int capset = -1, visset = -1;
  film_type.assign(atom->ntypes, -1.0);
  int iarg = 3;
  bool have_closure = false;
  while (iarg < narg) {
    const char *k = arg[iarg];
    auto need = [&](int n) {
      if (iarg + n >= narg) error->all(FLERR, "fix wet/bridge: missing value after a keyword");
    };
    if (strcmp(k, "model") == 0) {
      need(1);
      int nm = 0;
      const ModelOps *all = models(nm);
      for (int q = 0; q < nm; ++q)
        if (strcmp(arg[iarg + 1], all[q].name) == 0) ops = all + q;
      if (!ops) {
        std::string names;
        for (int q = 0; q < nm; ++q) names += std::string(q ? ", " : "") + all[q].name;
        error->all(FLERR, ("fix wet/bridge: model must be one of " + names).c_str());
      }
      iarg += 2;
    } else if (strcmp(k, "surface_tension") == 0) { need(1); sigma = atof(arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "viscosity") == 0) { need(1); mu = atof(arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "contact_angle") == 0) { need(1); theta = atof(arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "roughness") == 0) { need(1); roughness = atof(arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "film") == 0) { need(1); film_all = atof(arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "film_type") == 0) {
      need(atom->ntypes);
      for (int t = 0; t < atom->ntypes; ++t) film_type[t] = atof(arg[iarg + 1 + t]);
      iarg += 1 + atom->ntypes;
    } else if (strcmp(k, "capillary") == 0) { need(1); capset = yesno(arg[iarg + 1], error); iarg += 2;
    } else if (strcmp(k, "viscous") == 0) { need(1); visset = yesno(arg[iarg + 1], error); iarg += 2;
    } else if (strcmp(k, "simd") == 0) { need(1); simd = yesno(arg[iarg + 1], error); iarg += 2;
    } else if (strcmp(k, "max_bridges") == 0) { need(1); maxb = atoi(arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "form_gap") == 0) { need(1); form_gap = atof(arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "cutoff_factor") == 0) { need(1); cutoff_factor = atof(arg[iarg + 1]); iarg += 2;
    } else if (strcmp(k, "closure") == 0) {   // closure mono|poly NAME VALUE ... (closure_keys.def, all of them)
      need(1);
      const char *kind = arg[iarg + 1];
      if (strcmp(kind, "mono") == 0) clo.poly = 0;
      else if (strcmp(kind, "poly") == 0) clo.poly = 1;
      else error->all(FLERR, "fix wet/bridge: closure kind must be mono or poly");
      iarg += 2;
      int nk = 0;
      const wb::ClosureKey *keys = wb::closure_keys(nk);
      std::vector<char> got(nk, 0);
      for (bool more = true; more && iarg < narg;) {
        more = false;
        for (int q = 0; q < nk; ++q)
          if (strcmp(arg[iarg], keys[q].name) == 0) {
            need(1);
            if (got[q]) {
              char msg[256];
              snprintf(msg, sizeof msg, "fix wet/bridge: closure constant %s given twice", keys[q].name);
              error->all(FLERR, msg);
            }
            clo.*(keys[q].member) = atof(arg[iarg + 1]);
            got[q] = 1; more = true; iarg += 2;
            break;
          }
      }
      for (int q = 0; q < nk; ++q)
        if (!got[q]) {
          char msg[256];
          snprintf(msg, sizeof msg, "fix wet/bridge: closure constant %s missing (closure mono|poly then every name of closure_keys.def with its value)", keys[q].name);
          error->all(FLERR, msg);
        }
      have_closure = true;
    } else {
      char msg[256];
      snprintf(msg, sizeof msg, "fix wet/bridge: unknown keyword %s", k);
      error->all(FLERR, msg);
    }
  }
  if (!ops) error->all(FLERR, "fix wet/bridge: keyword model is required (a name of wet_bridge_models.h: A, B, C)");
  if (ops->needs_closure && !have_closure)
    error->all(FLERR, "fix wet/bridge: models B and C need the closure keyword (wetbridge.dem.inputs.fix_line writes the published one)");
  if (sigma < 0.0) error->all(FLERR, "fix wet/bridge: surface_tension must be >= 0");
  if (mu < 0.0) error->all(FLERR, "fix wet/bridge: viscosity must be >= 0");
  if (theta < 0.0 || theta > 0.5 * wb::PI) error->all(FLERR, "fix wet/bridge: contact_angle must be in [0, pi/2] rad");
  if (roughness <= 0.0 || roughness >= 1.0) error->all(FLERR, "fix wet/bridge: roughness (h_eps/d_p) must be in (0, 1)");
  if (form_gap < 0.0) error->all(FLERR, "fix wet/bridge: form_gap must be >= 0");
  if (maxb < 1 || maxb > 64) error->all(FLERR, "fix wet/bridge: max_bridges must be in [1, 64]");
  nb = ops->nb;
  __builtin_cpu_init();
  simd = simd && __builtin_cpu_supports("avx2");
  capillary = (capset < 0 ? true : capset) && sigma > 0.0;
  viscous = (visset < 0 ? true : visset) && mu > 0.0;
  par.sigma = sigma; par.mu = mu; par.theta = theta; par.roughness = roughness; par.dt = 0.0;
  par.k3 = wb::rupture_distance_cubed(1.0, theta);
  par.capillary = capillary; par.viscous = viscous; par.clo = clo;
  if (const char *msg = ops->check(par)) error->all(FLERR, msg);
  // reach of a bridge: the contact distance factor (2R + 1.1 D_rup)/(2R) of the largest bridge
  reach_factor = default_cutoff_factor();
  // narrow mode (default with form_gap 0 and an atom map): pair gran's list is not widened (bridges
  // form only at contact, which the plain list holds); partners of bridges beyond it are found by
  // tag (atom map, closest image) among the ghosts, whose cutoff is raised to the bridge reach
  narrow = cutoff_factor < 0.0 && form_gap == 0.0 && atom->map_style != 0;
  if (cutoff_factor < 0.0) cutoff_factor = narrow ? 1.0 : reach_factor;
  if (cutoff_factor < 1.0) error->all(FLERR, "fix wet/bridge: cutoff_factor must be >= 1");
  neighbor->register_contact_dist_factor(cutoff_factor);

  peratom_flag = 1; size_peratom_cols = 3; peratom_freq = 1;
  vector_flag = 1; size_vector = 6; global_freq = 1; extvector = 0;
  restart_peratom = 1; create_attribute = 1;
  comm_forward = ops->shares ? 3 : 2;   // liquid, bridge count (, the share L/n the model reads)
  force_reneighbor = 1; next_reneighbor = -1;   // see setup_pre_exchange

  scan_all = true;
  grow_arrays(atom->nmax);
  atom->add_callback(0);
  atom->add_callback(1);
  for (int i = 0; i < atom->nlocal; ++i) set_arrays(i);
}

FixWetBridge::~FixWetBridge() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(liquid); memory->destroy(nbridge); free(recblk); memory->sfree(rec); memory->destroy(btag);
  memory->destroy(out); free(hot); free(es);
  memory->sfree(touched);
}

/* ---------------- the bridge models (wet_bridge_models.h) ---------------- */

template <class M>
FixWetBridge::ModelOps FixWetBridge::ops_of() {
  ModelOps o;
  o.name = M::name(); o.nb = M::NB; o.shares = M::shares; o.needs_closure = M::needs_closure;
  o.step = &FixWetBridge::step_pairs<M>; o.write_back = &FixWetBridge::write_back<M>;
  o.save = &M::save; o.load = &M::load; o.reset_dt = &M::reset_dt;
  o.volume_bound = &M::volume_bound; o.check = &M::check;
  static_assert((int)M::NB <= (int)wb::REC_MAX, "a bridge record has at most REC_MAX doubles");
  return o;
}

const FixWetBridge::ModelOps *FixWetBridge::models(int &n) {
#define WB_MODEL_OPS(M) ops_of<wb::M>(),
  static const ModelOps all[] = {WB_MODELS(WB_MODEL_OPS)};
#undef WB_MODEL_OPS
  n = (int)(sizeof all / sizeof all[0]);
  return all;
}

int FixWetBridge::setmask() { return PRE_EXCHANGE | POST_FORCE; }

/* before the atoms move (exchange, sort): the records written back from the entries */
void FixWetBridge::pre_exchange() { sync_records(); }

/* the same before a run's setup and before write_restart, which exchanges the atoms and rebuilds
   the ghosts without a neighbour build. A "run N pre no" after it (no setup in LIGGGHTS 3.8) would
   step with neighbour lists (pair gran's and the entries here) that index atoms no longer there:
   outside a run's setup (write_restart, also inside `run ... every`), the first step of the next
   run is made a neighbour-build step */
void FixWetBridge::setup_pre_exchange() {
  sync_records();
  next_reneighbor = update->setupflag ? -1 : update->ntimestep + 1;
}

double FixWetBridge::default_cutoff_factor() const {
  // largest initial film among the types; bound the bridge volume by the model
  double h = film_all;
  for (double v : film_type) h = std::max(h, v);
  if (h <= 0.0) return 1.0;
  const double Vp = ops->volume_bound(h, clo);           // V_b/R^3 of the largest bridge
  return 1.0 + 0.5 * 1.1 * wb::rupture_distance(Vp, theta);  // (2R + 1.1 D_rup)/(2R)
}

void FixWetBridge::init() {
  if (force->newton_pair) error->all(FLERR, "fix wet/bridge requires newton off (pair gran with history does too)");
  int irequest = neighbor->request(this);
  neighbor->requests[irequest]->pair = 0;
  neighbor->requests[irequest]->fix = 1;
  neighbor->requests[irequest]->half = 0;
  neighbor->requests[irequest]->gran = 1;   // same as pair gran's list: a copy, no extra build
  init_ghost_cutoff();
  own_ghosts = comm->nprocs == 1 && atom->map_style != 0;
}

void FixWetBridge::init_list(int, NeighList *ptr) { list = ptr; }

/* narrow mode: ghosts out to (R_i + R_j) reach_factor + skin with the largest radius, so that the
   partner of every bridge (D <= D_rup) is present on this process until the next build */
void FixWetBridge::init_ghost_cutoff() {
  if (!narrow) return;
  double rmax = 0.0, all = 0.0;
  for (int i = 0; i < atom->nlocal; ++i) rmax = std::max(rmax, atom->radius[i]);
  MPI_Allreduce(&rmax, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  const double cut = 2.0 * all * reach_factor + neighbor->skin;
  if (comm->cutghostuser < cut) comm->cutghostuser = cut;
}

void FixWetBridge::init_liquid(int i) {
  const int t = atom->type[i] - 1;
  double h = (t >= 0 && t < (int)film_type.size() && film_type[t] >= 0.0) ? film_type[t] : film_all;
  liquid[i] = (h > 0.0 && (atom->mask[i] & groupbit)) ? wb::film_to_liquid(h, atom->radius[i]) : 0.0;
}

int FixWetBridge::find(int i, int tagj) const {
  const int *t = btag[i];
  const int n = nbridge[i];
  for (int k = 0; k < n; ++k)
    if (t[k] == tagj) return k;
  return -1;
}

/* one bridge state s (entry layout, seen from atom i) appended to i's records; swap: s is the
   partner's view (model C: phi_self and phi_other exchanged; the step constants are in tag order
   and the force caches symmetric, both copies hold them as they are) */
template <class M>
inline void FixWetBridge::append_record(int i, const double *s, int tagj, bool swap) {
  const int k = nbridge[i];
  if (k >= maxb + 2) error->one(FLERR, "fix wet/bridge: bridge capacity (max_bridges + 2) exceeded on one particle; raise max_bridges");
  double *r = rec[i] + k * M::NB;
  for (int q = 0; q < M::NB; ++q) r[q] = s[q];
  r[R_TAG] = tagj;
  if (swap) M::swap_view(r);
  btag[i][k] = tagj;
  nbridge[i] = k + 1;
}

void FixWetBridge::remove_bridge(int i, int k) {
  const int last = nbridge[i] - 1;
  if (k != last) {
    for (int q = 0; q < nb; ++q) rec[i][k * nb + q] = rec[i][last * nb + q];
    btag[i][k] = btag[i][last];
    touched[i * (maxb + 2) + k] = touched[i * (maxb + 2) + last];
  }
  nbridge[i] = last;
}

/* the time step changed: the models' step constants are recomputed at the next step */
void FixWetBridge::reset_dt() {
  for (int i = 0; i < atom->nlocal; ++i)
    for (int k = 0; k < nbridge[i]; ++k) ops->reset_dt(rec[i] + k * nb);
  for (size_t q = 0; q < pnbr.size(); ++q) ops->reset_dt(es + q * ES);
}

/* step-start state of every owned atom: liquid, bridge count, share (model C: the liquid each of
   its bridges sees), zero accumulators, radius, tag, group; the surface-liquid output */
void FixWetBridge::refresh_hot_owned() {
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; ++i) {
    if (liquid[i] < 0.0) init_liquid(i);
    Hot &h = hot[i];
    h.R = atom->radius[i]; h.tag = atom->tag[i]; h.in = (atom->mask[i] & groupbit) != 0; h.pend = 0;
    h.L0 = liquid[i]; h.n0 = nbridge[i]; h.share = nbridge[i] > 0 ? liquid[i] / h.n0 : 0.0;
    h.dl = 0.0; h.bl = 0.0;
    h.ob = NAN;                // out[i][1] written at the next step if i has entries or bridges
    out[i][0] = liquid[i] > 0.0 ? liquid[i] : 0.0;
    if (nbridge[i] == 0) out[i][1] = 0.0;
    out[i][2] = nbridge[i];
  }
  nchanged = 0;                // no atom waits to be finished (pend cleared above)
}

void FixWetBridge::setup(int) {
  // forces of the existing bridges only: no time has passed, nothing forms or ruptures. The
  // records are current (setup_pre_exchange wrote them back before the atoms moved)
  const int nlocal = atom->nlocal;
  refresh_hot_owned();
  build_pairs();                   // entries from the records, bridge partners included
  for (int i = 0; i < nlocal; ++i)  // bridges lost at this build: their liquid back at once
    if (hot[i].dl != 0.0) { liquid[i] += hot[i].dl; hot[i].dl = 0.0; }
  refresh_hot_owned();
  comm->forward_comm_fix(this);
  if (capillary || viscous) {
    double **x = atom->x, **v = atom->v, **f = atom->f;
    for (int i = 0; i < nlocal; ++i) {
      if (!hot[i].in) continue;
      for (int q = pstart[i]; q < pstart[i + 1]; ++q) {
        const double *s = es + (size_t)q * ES;
        if (s[R_TAG] == 0.0) continue;
        const bool two = pnbr[q] < 0;            // local pair: both sides from here
        const int j = two ? -pnbr[q] - 1 : pnbr[q];
        if (!hot[j].in) continue;
        const double V = s[R_V];
        const double Ri = hot[i].R, Rj = hot[j].R;
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double D = r - Ri - Rj;
        const double Reff = 2.0 * Ri * Rj / (Ri + Rj);
        double Fn = 0.0;
        if (capillary) Fn -= wb::mikami_force(V, D, Reff, sigma, theta);
        if (viscous) {
          const double vn = -((v[i][0] - v[j][0]) * dx + (v[i][1] - v[j][1]) * dy + (v[i][2] - v[j][2]) * dz) / r;
          Fn += wb::pitois_force(V, D, Reff, mu, vn, roughness * 2.0 * Reff);
        }
        const double sc = Fn / r;
        f[i][0] += sc * dx; f[i][1] += sc * dy; f[i][2] += sc * dz;
        if (two) { f[j][0] -= sc * dx; f[j][1] -= sc * dy; f[j][2] -= sc * dz; }
      }
    }
  }
  update_output();
  scan_all = false;
}

void FixWetBridge::post_force(int) {
  // step-start state of the owned atoms (hot): kept by the previous step's updates (and moved
  // with the atoms by copy_arrays); written afresh after a neighbour build at which atoms
  // arrived from another process (unpack_exchange: moved), new
  // atoms (set_arrays) or a write access to the liquid (liquid_for_write)
  const bool rebuild = pairs_ncalls != neighbor->ncalls;
  if (scan_all || (rebuild && moved)) refresh_hot_owned();
  scan_all = false;
  if (rebuild) moved = false;
  // liquid, bridge count, share at step start, for ghosts; on one process with an atom map every
  // ghost is an image of an owned atom, whose state (unchanged until the pair loop's end) the
  // pairs read instead (phot)
  if (!own_ghosts) comm->forward_comm_fix(this);
  if (rebuild) build_pairs();     // the entries and their bridges from the records
  stale = true;
  if (par.dt > 0.0 && par.dt != update->dt) reset_dt();  // a `timestep` between runs: new step constants
  par.dt = update->dt;
  (this->*ops->step)();           // the pair loop of this model (step_pairs<M>)
}

/* one step of every entry and bridge, for the model M (wet_bridge_models.h) */
template <class M>
void FixWetBridge::step_pairs() {
  double **x = atom->x, **v = atom->v, **f = atom->f;
  const int cap = maxb + 2;
  double *const x0 = x[0], *const v0 = v[0], *const f0 = f[0], *const o0 = out[0];
  Hot *const H = hot;
  const wb::Params &P = par;
  const bool forces = capillary || viscous;
  // members the loop reads, as locals (no reload after each store through a pointer)
  int *const nbr = nbridge;
  double *const liq = liquid, *const es0 = es;
  const double fgap = form_gap;
  const int mb = maxb;
  // the atoms to finish after the loop (build_pairs may have listed some): each once
  int *const ch = changed.data();
  int nch = nchanged;
  auto mark = [&](Hot &h, const int k) __attribute__((always_inline)) {
    if (!h.pend) { h.pend = 1; ch[nch++] = k; }
  };
  // One entry (i, j), i owned, with its bridge state s (partner tag 0: no bridge). two: j is owned
  // too and the pair is done once, here, for both atoms (its one bridge); otherwise (j a ghost, or
  // a bridge partner found by tag) only i's side: i updates its own copy of the bridge, its liquid
  // (dl) and force, and j's process does j's side. Every value is computed from step-start data
  // (liquid, bridge counts, positions, velocities) with the kernels evaluated in tag order, so
  // both copies of a bridge stay bit-identical however the pair is split between processes.
  // (inlined into the loop below: as a call it cost 3-4% more instructions on the bridged beds)
  auto pair = [&](const int i, const int j, Hot &hj, const bool two, double *s, const double dx, const double dy,
                  const double dz, const double rsq) __attribute__((always_inline)) {
    Hot &hi = H[i];
    const double Ri = hi.R, Rj = hj.R;
    const double radsum = Ri + Rj;
    const double touch = radsum + fgap;
    const bool has = s[R_TAG] != 0.0;
    if (!has && rsq >= touch * touch) return;                    // no bridge, not touching
    mark(hi, i);                                                  // finished at the step's end
    if (two) mark(hj, j);
    const double r = std::sqrt(rsq);
    const double D = r - radsum;
    const int tagi = hi.tag, tagj = hj.tag;
    const bool ifirst = tagi < tagj;
    const double Reff = 2.0 * Ri * Rj / radsum;
    double V;
    if (has) {
      V = s[R_V];
      if (wb::ruptured(D, M::rupture_d3(s, V, Reff, P))) {   // rupture (6.13): halves back
        hi.dl += 0.5 * V;
        --nbr[i];
        s[R_TAG] = 0.0;
        if (two) { hj.dl += 0.5 * V; --nbr[j]; }
        if (ifirst || two) ++nruptured;
        return;
      }
      if (M::fills) {
        double di, dj;
        M::evolve(s, V, Reff, ifirst, hi.share, hj.share, P, di, dj);   // shares: liquid / bridges at step start
        hi.dl += di;
        if (two) hj.dl += dj;
      }
    } else {
      // formation at contact; decisions use step-start data known to both processes
      if (hi.n0 >= mb || hj.n0 >= mb) return;
      const Hot &hp = ifirst ? hi : hj, &ho = ifirst ? hj : hi;   // p: the smaller tag
      const wb::Side sp = {hp.L0, hp.R, hp.n0}, so = {ho.L0, ho.R, ho.n0};
      double cp = 0.0, co = 0.0;
      typename M::Formed fm;
      M::form(P, sp, so, cp, co, fm);
      if (cp < 0.0) cp = 0.0;
      if (co < 0.0) co = 0.0;
      V = cp + co;
      if (!(V > 0.0)) return;
      if (nbr[i] >= cap || (two && nbr[j] >= cap))
        error->one(FLERR, "fix wet/bridge: bridge capacity (max_bridges + 2) exceeded on one particle; raise max_bridges");
      s[R_TAG] = tagj; s[R_V] = V;
      M::init(s, V, Reff, ifirst, fm, P);
      hi.dl -= ifirst ? cp : co;
      ++nbr[i];
      if (two) { hj.dl -= ifirst ? co : cp; ++nbr[j]; }
      if (ifirst || two) ++nformed;
    }
    hi.bl += V;
    if (two) hj.bl += V;
    if (forces) {
      double vn = 0.0;                                  // normal approach speed (> 0 approaching)
      if (viscous) {
        const double *vi = v0 + 3 * i, *vj = v0 + 3 * j;
        vn = -((vi[0] - vj[0]) * dx + (vi[1] - vj[1]) * dy + (vi[2] - vj[2]) * dz) / r;
      }
      if (M::batched) {         // the force in the batch (see flush_forces)
        const int b = nfbuf;
        fi_[b] = i; fj_[b] = two ? j : -1; fdx[b] = dx; fdy[b] = dy; fdz[b] = dz; fr[b] = r;
        fV[b] = V; fD[b] = D; fR[b] = Reff; fvn[b] = vn;
        if (++nfbuf == FBATCH) flush_forces(f0);
        return;
      }
      const double sc = M::force(s, V, D, Reff, vn, P) / r;   // Fn > 0 pushes i away from j
      double *fi = f0 + 3 * i;
      fi[0] += sc * dx; fi[1] += sc * dy; fi[2] += sc * dz;
      if (two) { double *fj = f0 + 3 * j; fj[0] -= sc * dx; fj[1] -= sc * dy; fj[2] -= sc * dz; }   // = j's side exactly
    }
  };

  // the active atoms in memory order (build_pairs), each with its entries: partners that are
  // ghosts or found by tag (one side), and owned partners of larger index (both sides). Every
  // atom a pair touched (or whose bridge was lost at the build) is in changed and is finished
  // after the loop, when no pair reads its step-start values any more
  const int *pj = pnbr.data(), *ac = act.data(), *ph = phot.data();
  const double *et = etouch.data();
  const int nact = (int)act.size() / 3;
  const int PQ = 8;                     // prefetch distance (entries) for the partners' data
  const int nent = (int)pnbr.size();
  for (int a = 0; a < nact; ++a) {
    const int i = ac[3 * a], q0 = ac[3 * a + 1], q1 = ac[3 * a + 2];
    const double xi = x0[3 * i], yi = x0[3 * i + 1], zi = x0[3 * i + 2];
    for (int q = q0; q < q1; ++q) {
      if (q + PQ < nent) {              // the partner's data for an entry PQ ahead (any atom's): its
        const int e = pj[q + PQ], jf = e < 0 ? -e - 1 : e;   // position; with a bridge also the rest
        __builtin_prefetch(x0 + 3 * jf, 0, 3);
        if (es0[(size_t)(q + PQ) * ES + R_TAG] != 0.0) {
          __builtin_prefetch(H + ph[q + PQ], 1, 3);
          if (viscous) __builtin_prefetch(v0 + 3 * jf, 0, 3);
          if (e < 0 && forces) __builtin_prefetch(f0 + 3 * jf, 1, 3);
        }
      }
      const bool two = pj[q] < 0;
      const int j = two ? -pj[q] - 1 : pj[q];
      double *s = es0 + (size_t)q * ES;
      const double dx = xi - x0[3 * j], dy = yi - x0[3 * j + 1], dz = zi - x0[3 * j + 2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      if (s[R_TAG] == 0.0 && rsq >= et[q]) continue;   // no bridge, not touching: pair's first test
      Hot &hj = H[ph[q]];
      if (!hj.in) {                     // partner left the group (between runs): its bridge is lost
        if (s[R_TAG] != 0.0) {
          H[i].dl += 0.5 * s[R_V]; --nbr[i]; ++nlost;
          mark(H[i], i);
          if (two) { hj.dl += 0.5 * s[R_V]; --nbr[j]; ++nlost; mark(hj, j); }
          s[R_TAG] = 0.0;
        }
        continue;
      }
      pair(i, j, hj, two, s, dx, dy, dz, rsq);
    }
  }
  flush_forces(f0);
  // the touched atoms: bridge liquid (written only when it changed), and the step's change of
  // liquid and bridge count (every pair above read the step-start values)
  for (int c = 0; c < nch; ++c) {
    const int i = ch[c];
    Hot &h = H[i];
    h.pend = 0;
    const double ob = 0.5 * h.bl;
    h.bl = 0.0;
    if (h.in && !(ob == h.ob)) { o0[3 * i + 1] = ob; h.ob = ob; }   // (outside the group: as it was)
    const int n = nbr[i];
    if (h.dl != 0.0 || n != h.n0) {
      const double L = liq[i] + h.dl;
      liq[i] = L;
      h.dl = 0.0;
      o0[3 * i] = L > 0.0 ? L : 0.0;
      o0[3 * i + 2] = n;
      h.L0 = L;
      h.n0 = n;
      h.share = n > 0 ? L / h.n0 : 0.0;
    }
  }
  nchanged = 0;
}

/* Model C's bridge forces, FBATCH pairs at a time, in the order post_force queued them, added to
   f in that order. The pairs of a batch are independent: their log/exp chains overlap in the CPU
   (inline, each pair's chain follows its filling step and waits for it). Scalar (simd no, or a CPU
   without AVX2): the kernels of wet_bridge_kernels.h (Mikami 6.14 in one fused evaluation, Pitois
   6.15-6.16), bitwise the inline result. simd yes (default): the same kernels 4 pairs at a time
   (wet_bridge_simd.cpp). */
void FixWetBridge::flush_forces(double *f0) {
  if (nfbuf == 0) return;
  if (simd) {                 // padded to whole vectors with harmless lanes
    for (int b = nfbuf; b % 4; ++b) { fV[b] = 1.0; fD[b] = 0.0; fR[b] = 1.0; fvn[b] = 0.0; }
    wetbridge_batch_forces_avx2((nfbuf + 3) / 4 * 4, fV, fD, fR, fvn, sigma, theta, mu, roughness, capillary, viscous, fF);
  } else {
    for (int b = 0; b < nfbuf; ++b) {
      double Fn = 0.0;                                  // > 0 pushes i away from j
      if (capillary) Fn -= wb::mikami_force(fV[b], fD[b], fR[b], sigma, theta);
      if (viscous) Fn += wb::pitois_force(fV[b], fD[b], fR[b], mu, fvn[b], roughness * 2.0 * fR[b]);
      fF[b] = Fn;
    }
  }
  for (int b = 0; b < nfbuf; ++b) {
    const double sc = fF[b] / fr[b];
    double *fi = f0 + 3 * fi_[b];
    fi[0] += sc * fdx[b]; fi[1] += sc * fdy[b]; fi[2] += sc * fdz[b];
    if (fj_[b] >= 0) { double *fj = f0 + 3 * fj_[b]; fj[0] -= sc * fdx[b]; fj[1] -= sc * fdy[b]; fj[2] -= sc * fdz[b]; }
  }
  nfbuf = 0;
}

/* The entries post_force looks at until the next build, with their bridges: the pairs of the
   neighbour list closer than R_i + R_j + form_gap + skin, or carrying a bridge. With a build
   whenever an atom moved by more than skin/2 (neigh_modify delay 0 every 1 check yes), no other
   pair can come into contact before the next build, and bridges form only at contact; otherwise
   all pairs. Entries per owned atom (CSR pstart/pnbr): a ghost partner j as j (i's side only),
   an owned partner of larger index as -j-1 (both sides, done once), narrow mode's bridge partners
   found by tag as j (i's side only: each atom finds its own), or as -j-1 when j is owned, of larger
   index and its own closest image (both sides, done once). Each entry's bridge state (es) is
   copied from the records (i's copy); a bridge of the records without an entry is lost: its half
   goes back to the atom (dl, applied with this step's changes; the atom in changed). act: the
   atoms of the group with entries, in memory order. Needs the owned atoms' hot state (refresh_hot_owned). */
void FixWetBridge::build_pairs() {
  // the records first: normally written back already (pre_exchange, or before the first copy of
  // an atom); a build not preceded by pre_exchange finds the atoms where the entries left them
  sync_records();
  pairs_ncalls = neighbor->ncalls;
  pairs.clear();
  const bool safe = neighbor->dist_check && neighbor->every == 1 && neighbor->delay == 0;
  const double skin = neighbor->skin;
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  double **x = atom->x;
  double *radius = atom->radius;
  int *tag = atom->tag, *mask = atom->mask;
  for (int i = nlocal; i < nall; ++i) {
    hot[i].R = radius[i]; hot[i].tag = tag[i]; hot[i].in = (mask[i] & groupbit) != 0;
  }
  for (int ii = 0; ii < list->inum; ++ii) {
    const int i = list->ilist[ii];
    const int jnum = list->numneigh[i];
    if (jnum == 0) continue;   // most atoms of a dilute bed
    const int *jlist = list->firstneigh[i];
    const double xi = x[i][0], yi = x[i][1], zi = x[i][2];
    for (int jj = 0; jj < jnum; ++jj) {
      const int j = jlist[jj] & NEIGHMASK;
      bool keep = !safe;
      if (!keep) {
        const double dx = xi - x[j][0], dy = yi - x[j][1], dz = zi - x[j][2];
        const double c = (radius[i] + radius[j] + form_gap + skin) * (1.0 + 1e-10);
        keep = dx * dx + dy * dy + dz * dz < c * c
            || (nbridge[i] > 0 && find(i, tag[j]) >= 0)
            || (j < nlocal && nbridge[j] > 0 && find(j, tag[i]) >= 0);
      }
      if (keep) { pairs.push_back(std::min(i, j)); pairs.push_back(std::max(i, j)); }
    }
  }
  const int np = (int)pairs.size() / 2;
  // list entries under the smaller index (both sides if both owned), with their bridges; the
  // records found are marked in touched (zero for every record outside build_pairs)
  const int cap = maxb + 2;
  std::vector<int> &ls = w_ls, &ln = w_ln, &lki = w_lki, &fl = w_fl, &extra = w_extra, &eki = w_eki;
  std::vector<int> &withb = w_withb;
  std::vector<char> &seen = w_seen;   // work arrays (members: no allocation per build)
  ls.assign(nlocal + 1, 0); ln.resize(np); lki.assign(np, -1);
  seen.assign(nlocal, 0);
  for (int p = 0; p < np; ++p) {
    ++ls[pairs[2 * p] + 1];
    seen[pairs[2 * p]] = 1;
    if (pairs[2 * p + 1] < nlocal) seen[pairs[2 * p + 1]] = 1;
  }
  // one pass over the owned atoms: list offsets; the atoms with bridges (withb: the passes over
  // records visit only these); seen (memory order, w_seenl): every atom with list entries (either
  // side) or bridges, the only ones that can have entries (the extras below are atoms of withb)
  withb.clear();
  w_seenl.clear();
  for (int i = 0; i < nlocal; ++i) {
    ls[i + 1] += ls[i];
    if (nbridge[i] > 0) { withb.push_back(i); seen[i] = 1; }
    if (seen[i]) w_seenl.push_back(i);
  }
  {
    fl.assign(ls.begin(), ls.end() - 1);
    for (int p = 0; p < np; ++p) {
      const int i = pairs[2 * p], j = pairs[2 * p + 1], q = fl[i]++;
      ln[q] = j < nlocal ? -j - 1 : j;
      int ki = -1, kj = -1;
      if (nbridge[i] > 0 && (ki = find(i, tag[j])) >= 0) touched[(size_t)i * cap + ki] = 1;
      if (j < nlocal && nbridge[j] > 0 && (kj = find(j, tag[i])) >= 0) touched[(size_t)j * cap + kj] = 1;
      if (j < nlocal && (ki < 0) != (kj < 0))
        error->one(FLERR, "fix wet/bridge: the two copies of a bridge disagree (internal error)");
      lki[q] = ki;
    }
  }
  // narrow mode: bridges without a list entry (gap beyond the plain list): the partner found by
  // tag, the image closest to i. An owned partner of larger index that is its own closest image:
  // one entry for both sides (-j-1, as a list pair of two owned atoms); otherwise one side each
  // (each atom finds its own). Other unmatched records: lost (partner not on this process)
  extra.clear();               // (i, encoded j, slot)
  for (const int i : withb) {
    char *t = touched + (size_t)i * cap;
    for (int k = 0; k < nbridge[i]; ++k) {
      if (t[k]) continue;
      int j = narrow ? atom->map(btag[i][k]) : -1;
      if (j >= 0) {
        j = domain->closest_image(i, j);
        int enc = j;
        if (j > i && j < nlocal) {
          const int kj = find(j, tag[i]);
          if (kj < 0) error->one(FLERR, "fix wet/bridge: the two copies of a bridge disagree (internal error)");
          char &tj = touched[(size_t)j * cap + kj];
          if (!tj) { tj = 1; enc = -j - 1; }
        }
        extra.push_back(i); extra.push_back(enc); extra.push_back(k);
        t[k] = 1;
      }
    }
  }
  const int ne = (int)extra.size() / 3;
  // eki: record slot of each entry (-1: none)
  if (ne == 0) {
    pstart.swap(ls); pnbr.swap(ln); eki.swap(lki);
  } else {                     // merge: each atom's list entries, then its extras (extra is in
                               // memory order of i: withb's)
    pstart.resize(nlocal + 1);   // ls shifted by the extras of the atoms before: piecewise
    int add = 0, lo = 0;
    for (int e = 0; e < ne;) {
      const int i = extra[3 * e];
      for (int k = lo; k <= i; ++k) pstart[k] = ls[k] + add;
      for (; e < ne && extra[3 * e] == i; ++e) ++add;
      lo = i + 1;
    }
    for (int k = lo; k <= nlocal; ++k) pstart[k] = ls[k] + add;
    const int n = pstart[nlocal];
    pnbr.resize(n); eki.resize(n);
    int e = 0;
    for (const int i : w_seenl) {   // the other atoms have neither list entries nor extras
      int d = pstart[i];
      for (int q = ls[i]; q < ls[i + 1]; ++q, ++d) { pnbr[d] = ln[q]; eki[d] = lki[q]; }
      for (; e < ne && extra[3 * e] == i; ++e, ++d) { pnbr[d] = extra[3 * e + 1]; eki[d] = extra[3 * e + 2]; }
    }
  }
  // the entries' bridge states (i's copy of the records)
  const size_t n = pnbr.size();
  if (n * ES > es_cap) {
    free(es);
    es_cap = std::max(n * ES * 5 / 4, (size_t)64 * ES);
    void *p = NULL;
    if (posix_memalign(&p, 64, es_cap * sizeof(double)) != 0) error->one(FLERR, "fix wet/bridge: out of memory for the entries");
    es = (double *)p;
  }
  memset(es, 0, n * ES * sizeof(double));
  for (const int i : withb)
    for (int q = pstart[i]; q < pstart[i + 1]; ++q)
      if (eki[q] >= 0) memcpy(es + (size_t)q * ES, rec[i] + eki[q] * nb, nb * sizeof(double));
  // records without an entry: lost, their half back to the atom with this step's changes
  changed.resize(std::max(nlocal, 1));   // step_pairs' list of touched atoms (each once)
  for (const int i : withb) {   // touched is zero beyond an atom's bridges
    char *t = touched + (size_t)i * cap;
    for (int k = nbridge[i] - 1; k >= 0; --k) {
      if (t[k]) { t[k] = 0; continue; }
      hot[i].dl += 0.5 * rec[i][k * nb + R_V];
      if (!hot[i].pend) { hot[i].pend = 1; changed[nchanged++] = i; }
      remove_bridge(i, k);     // moves the last record (already reset) into k
      nlost += 1;
    }
  }
  // act: the atoms of the group with entries (seen: every atom with list entries, either side, or
  // bridges; the partners only are finished through changed), with each entry's touching distance
  // squared, as pair computes it (R_i + R_j + form_gap)^2
  act.clear();
  etouch.resize(n);
  phot.resize(n);
  for (const int i : w_seenl)
    if ((mask[i] & groupbit) && pstart[i] < pstart[i + 1]) {
      act.push_back(i); act.push_back(pstart[i]); act.push_back(pstart[i + 1]);
      for (int q = pstart[i]; q < pstart[i + 1]; ++q) {
        const int e = pnbr[q], j = e < 0 ? -e - 1 : e;
        const double t = hot[i].R + hot[j].R + form_gap;
        etouch[q] = t * t;
        int h = j;
        if (own_ghosts && j >= nlocal) {   // a periodic image: its owned atom (atom map)
          h = atom->map(tag[j]);
          if (h < 0 || h >= nlocal) error->one(FLERR, "fix wet/bridge: a ghost without its owned atom in a serial run (internal error)");
        }
        phot[q] = h;
      }
    }
  stale = false;               // records and entries agree
}

/* the entries' bridges written back to the records (both copies of a pair of two owned atoms),
   before anything reads the records: exchange and sort of atoms, restart files, totals */
void FixWetBridge::sync_records() {
  if (!stale) return;
  (this->*ops->write_back)();
  stale = false;
}

template <class M>
void FixWetBridge::write_back() {
  // only the atoms seen at the last build (memory order) can have entries or bridges: the others
  // had none then, and a bridge forms only on an entry
  const std::vector<int> &sl = w_seenl;
  const int n = (int)sl.size();
  std::vector<int> &count = w_count;
  count.resize(n);
  for (int k = 0; k < n; ++k) { count[k] = nbridge[sl[k]]; nbridge[sl[k]] = 0; }
  int *tag = atom->tag;
  for (const int i : sl)
    for (int q = pstart[i]; q < pstart[i + 1]; ++q) {
      const double *s = es + (size_t)q * ES;
      if (s[R_TAG] == 0.0) continue;
      const bool two = pnbr[q] < 0;
      append_record<M>(i, s, (int)s[R_TAG], false);
      if (two) append_record<M>(-pnbr[q] - 1, s, tag[i], true);
    }
  for (int k = 0; k < n; ++k)
    if (nbridge[sl[k]] != count[k]) error->one(FLERR, "fix wet/bridge: bridge count and entries disagree (internal error)");
}
void FixWetBridge::update_output() {
  sync_records();
  for (int i = 0; i < atom->nlocal; ++i) {
    double b = 0.0;
    for (int k = 0; k < nbridge[i]; ++k) b += rec[i][k * nb + R_V];
    out[i][0] = liquid[i] > 0.0 ? liquid[i] : 0.0;
    out[i][1] = 0.5 * b;
    out[i][2] = nbridge[i];
  }
}

/* the bridges of the owned atoms with a partner of larger tag (each bridge once over all ranks):
   tags2[2 k], tags2[2 k + 1] = tag_i, tag_j and vol[k] = V_b, k < max; returns the count (not
   collective; a count above max: call again with room for it) */
int FixWetBridge::bridge_pairs(int *tags2, double *vol, int max) {
  sync_records();
  int n = 0;
  for (int i = 0; i < atom->nlocal; ++i)
    for (int k = 0; k < nbridge[i]; ++k) {
      const int tj = (int)rec[i][k * nb + R_TAG];
      if (tj <= atom->tag[i]) continue;
      if (n < max) { tags2[2 * n] = atom->tag[i]; tags2[2 * n + 1] = tj; vol[n] = rec[i][k * nb + R_V]; }
      ++n;
    }
  return n;
}
void FixWetBridge::totals(double *res) {
  sync_records();
  double loc[6] = {0, 0, 0, (double)nformed, (double)nruptured, 0.5 * (double)nlost};  // lost: counted on both sides
  for (int i = 0; i < atom->nlocal; ++i) {
    if (liquid[i] > 0.0) loc[0] += liquid[i];
    for (int k = 0; k < nbridge[i]; ++k) loc[1] += 0.5 * rec[i][k * nb + R_V];
    loc[2] += 0.5 * nbridge[i];
  }
  MPI_Allreduce(loc, res, 6, MPI_DOUBLE, MPI_SUM, world);
}

double FixWetBridge::compute_vector(int n) {
  double *tot = vector_totals;
  if (last_vector_step != update->ntimestep) { totals(tot); last_vector_step = update->ntimestep; }
  return (n >= 0 && n < 6) ? tot[n] : 0.0;
}

void *FixWetBridge::extract(const char *name, int &dim) {
  if (strcmp(name, "liquid") == 0) { dim = 1; return liquid_for_write(); }
  if (strcmp(name, "nbridge") == 0) { dim = 1; return nbridge; }
  return NULL;
}

/* ---------------- per-atom storage ---------------- */

void FixWetBridge::grow_arrays(int nmax_new) {
  const int cap = maxb + 2;
  memory->grow(liquid, nmax_new, "wet/bridge:liquid");
  memory->grow(nbridge, nmax_new, "wet/bridge:nbridge");
  {   // the record block, 2 MiB aligned: model C's records on cache lines; transparent huge
      // pages (fewer TLB misses; a hint, may be refused)
    const size_t per = (size_t)cap * nb, page = (size_t)2 << 20;
    const size_t bytes = std::max(page, ((size_t)nmax_new * per * sizeof(double) + page - 1) / page * page);
    void *blk = NULL;
    if (posix_memalign(&blk, page, bytes) != 0) error->one(FLERR, "fix wet/bridge: out of memory for the bridge records");
    madvise(blk, bytes, MADV_HUGEPAGE);
    if (recblk) { memcpy(blk, recblk, (size_t)nmax * per * sizeof(double)); free(recblk); }
    recblk = (double *)blk;
    rec = (double **)memory->srealloc(rec, (size_t)std::max(nmax_new, 1) * sizeof(double *), "wet/bridge:rec");
    for (int i = 0; i < nmax_new; ++i) rec[i] = recblk + (size_t)i * per;
  }
  memory->grow(btag, nmax_new, cap, "wet/bridge:btag");
  memory->grow(out, nmax_new, 3, "wet/bridge:out");
  {
    void *p = NULL;
    if (posix_memalign(&p, 64, (size_t)std::max(nmax_new, 1) * sizeof(Hot)) != 0)
      error->one(FLERR, "fix wet/bridge: out of memory");
    if (hot) { memcpy(p, hot, (size_t)nmax * sizeof(Hot)); free(hot); }
    hot = (Hot *)p;
  }
  touched = (char *)memory->srealloc(touched, (size_t)nmax_new * cap, "wet/bridge:touched");
  if (nmax_new > nmax) memset(touched + (size_t)nmax * cap, 0, (size_t)(nmax_new - nmax) * cap);
  for (int i = nmax; i < nmax_new; ++i) { nbridge[i] = 0; liquid[i] = -1.0; memset(hot + i, 0, sizeof(Hot)); }
  nmax = nmax_new;
  array_atom = out;
}

void FixWetBridge::copy_arrays(int i, int j, int) {
  sync_records();
  liquid[j] = liquid[i];
  nbridge[j] = nbridge[i];
  memcpy(rec[j], rec[i], sizeof(double) * nb * nbridge[i]);
  memcpy(btag[j], btag[i], sizeof(int) * nbridge[i]);
  out[j][0] = out[i][0]; out[j][1] = out[i][1]; out[j][2] = out[i][2];
  hot[j] = hot[i];             // the step-start state moves with the atom (between steps: nothing
                               // accumulated, none pending), so a sort needs no refresh of hot;
                               // touched: zero for every atom outside build_pairs (grow_arrays)
}

/* an atom whose arrays were just written: no record marked (its step-start state in hot is
   written at the next neighbour build, which follows every exchange and sort) */
void FixWetBridge::reset_step_state(int i) {
  memset(touched + (size_t)i * (maxb + 2), 0, maxb + 2);
}

void FixWetBridge::set_arrays(int i) {
  liquid[i] = -1.0;   // initialised from the film at the next step (radius known then)
  nbridge[i] = 0;
  out[i][0] = out[i][1] = out[i][2] = 0.0;
  reset_step_state(i);
  scan_all = true;
}

int FixWetBridge::pack_exchange(int i, double *buf) {
  sync_records();
  int m = 0;
  buf[m++] = liquid[i];
  buf[m++] = nbridge[i];
  for (int q = 0; q < nb * nbridge[i]; ++q) buf[m++] = rec[i][q];
  return m;
}

int FixWetBridge::unpack_exchange(int nlocal, double *buf) {
  int m = 0;
  liquid[nlocal] = buf[m++];
  nbridge[nlocal] = (int)buf[m++];
  for (int q = 0; q < nb * nbridge[nlocal]; ++q) rec[nlocal][q] = buf[m++];
  for (int k = 0; k < nbridge[nlocal]; ++k) btag[nlocal][k] = (int)rec[nlocal][k * nb + R_TAG];
  reset_step_state(nlocal);
  moved = true;
  return m;
}

int FixWetBridge::pack_restart(int i, double *buf) {
  sync_records();
  int m = 1;
  buf[m++] = liquid[i];
  buf[m++] = nbridge[i];
  for (int k = 0; k < nbridge[i]; ++k)
  {
    const double *r = rec[i] + k * nb;
    double two[2];
    ops->save(r, two);
    buf[m++] = r[R_TAG]; buf[m++] = r[R_V]; buf[m++] = two[0]; buf[m++] = two[1];
  }
  buf[0] = m;
  return m;
}

void FixWetBridge::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  int m = 0;
  for (int n = 0; n < nth; ++n) m += static_cast<int>(extra[nlocal][m]);
  m++;
  liquid[nlocal] = extra[nlocal][m++];
  nbridge[nlocal] = (int)extra[nlocal][m++];
  if (nbridge[nlocal] < 0 || nbridge[nlocal] > maxb + 2)
    error->one(FLERR, "fix wet/bridge: the restart file holds more bridges per atom than max_bridges + 2 of this fix");
  for (int k = 0; k < nbridge[nlocal]; ++k) {
    double *r = rec[nlocal] + k * nb;
    r[R_TAG] = extra[nlocal][m++]; r[R_V] = extra[nlocal][m++];
    ops->load(r, extra[nlocal] + m);   // the model's two values; its caches invalid (refreshed at the next step)
    m += 2;
    btag[nlocal][k] = (int)r[R_TAG];
  }
  reset_step_state(nlocal);
}

int FixWetBridge::size_restart(int i) { return 3 + NREC * nbridge[i]; }
int FixWetBridge::maxsize_restart() { return 3 + NREC * (maxb + 2); }

int FixWetBridge::pack_comm(int n, int *lst, double *buf, int, int *) {
  const Hot *const h = hot;
  if (ops->shares)
    for (int q = 0; q < n; ++q, buf += 3) {
      const Hot &x = h[lst[q]];
      buf[0] = x.L0; buf[1] = x.n0; buf[2] = x.share;
    }
  else
    for (int q = 0; q < n; ++q, buf += 2) {
      const Hot &x = h[lst[q]];
      buf[0] = x.L0; buf[1] = x.n0;
    }
  return comm_forward;   // LIGGGHTS 3.8: values per atom
}

void FixWetBridge::unpack_comm(int n, int first, double *buf) {
  Hot *const h = hot + first;
  if (ops->shares)
    for (int q = 0; q < n; ++q, buf += 3) { h[q].L0 = buf[0]; h[q].n0 = buf[1]; h[q].share = buf[2]; }
  else
    for (int q = 0; q < n; ++q, buf += 2) { h[q].L0 = buf[0]; h[q].n0 = buf[1]; }
}

double FixWetBridge::memory_usage() {
  return (double)nmax * (sizeof(double) * (1 + (maxb + 2) * nb + 3) + sizeof(Hot) + sizeof(int) * (maxb + 3) + maxb + 2)
         + (double)es_cap * sizeof(double) + (double)pnbr.size() * sizeof(int);
}
