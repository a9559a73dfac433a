/* fix wet/bridge: liquid bridges between wet particles, models A, B and C of
   M. Wu, PhD thesis TU Graz 2017, chapter 6 (syntax: docs/fix_wet_bridge.md). */
#ifndef WETBRIDGE_FIX_WET_BRIDGE_H
#define WETBRIDGE_FIX_WET_BRIDGE_H

#include "fix.h"
#include "wet_bridge_models.h"
#include <vector>

namespace LAMMPS_NS {

class FixWetBridge : public Fix {
 public:
  FixWetBridge(class LAMMPS *, int, char **);
  ~FixWetBridge();
  int setmask();
  void init();
  void init_list(int, class NeighList *);
  void setup(int);
  void setup_pre_exchange();
  void pre_exchange();
  void post_force(int);
  void end_of_step() {}

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int);
  int maxsize_restart();
  int pack_comm(int, int *, double *, int, int *);
  void unpack_comm(int, int, double *);

  double compute_vector(int);
  void *extract(const char *, int &);
  double memory_usage();

  void totals(double *out);   // global: surface liquid, bridge liquid, bridges, formed, ruptured, lost
  int bridge_pairs(int *tags2, double *vol, int max);   // this rank's bridges (tag_i < tag_j), count

  // public for the C API
  double *liquid;             // surface liquid per atom (volume)
  /* the liquid for writing from outside (C API, extract): the next step re-reads every atom's */
  double *liquid_for_write() { scan_all = true; return liquid; }

 private:
  // a bridge model's entry points that are not per pair (restart, copies, set-up) and its pair
  // loop (step_pairs<M>), from the registry WB_MODELS of wet_bridge_models.h
  struct ModelOps {
    const char *name;
    int nb;                         // doubles per bridge record
    bool shares, needs_closure;
    void (FixWetBridge::*step)();
    void (FixWetBridge::*write_back)();   // sync_records for this model
    void (*save)(const double *, double *);
    void (*load)(double *, const double *);
    void (*reset_dt)(double *);
    double (*volume_bound)(double, const wetbridge::Closure &);
    const char *(*check)(const wetbridge::Params &);
  };
  template <class M> static ModelOps ops_of();
  template <class M> void step_pairs();
  template <class M> void write_back();
  static const ModelOps *models(int &n);
  const ModelOps *ops;        // the model of this fix
  enum { NREC = 4 };          // restart record per bridge: partner tag, V_b, the model's two values (save)
  enum { R_TAG = wetbridge::REC_TAG, R_V = wetbridge::REC_V };   // every record; the rest: the model's
  int nb;                     // stride of one bridge in rec (the model's NB)
  int maxb;                   // bridges per particle
  double sigma, mu, theta, roughness, cutoff_factor, form_gap;
  bool capillary, viscous;
  wetbridge::Closure clo;
  wetbridge::Params par;      // what the model reads (set in the constructor; dt each step)
  std::vector<double> film_type;   // h0+ per atom type (index type-1); -1: none
  double film_all;

  int *nbridge;               // bridges per atom (kept current every step)
  double **rec;               // [cap*nb] per atom: its bridges (layout above), rows of recblk; between
                              // neighbour builds the bridges live in the entries (es), and rec is
                              // written back from them (sync_records) before anything reads it
  double *recblk;             // the record block (2 MiB aligned)
  int **btag;                 // [cap] partner tags (contiguous copy of rec's tags, for find)
  double **out;               // per-atom output: surface liquid, bridge liquid (half of each V_b), bridges
  char *touched;              // [nmax*maxb] (build_pairs only)
  // per atom (owned + ghost), one cache line: what a pair reads of its partner, and the
  // accumulators of an owned atom. Step-start values L0, n0, share of ghosts by forward comm;
  // ob: the bridge liquid last written to out[i][1] (NaN: to be written); in: in the group;
  // pend: an owned atom in this step's list of atoms to finish (changed)
  struct Hot { double R, L0, n0, share, dl, bl; int tag; char in, pend; double ob; };
  Hot *hot;
  bool moved;                 // atoms arrived (unpack_exchange) since the last refresh of hot:
                              // radius, tag, group of the owned atoms read anew
  int nmax, ncomm_max;
  class NeighList *list;
  std::vector<int> pairs;     // (i, j) of the list entries that can matter until the next build
  std::vector<int> pstart, pnbr;   // entries of each owned atom (CSR) from pairs
  std::vector<double> etouch;      // per entry: (R_i + R_j + form_gap)^2, the touching test
  std::vector<int> phot;           // per entry: where j's step-start state is in hot (j; on one
                                   // process, for a ghost j, the owned atom it images)
  bool own_ghosts;                 // one process and an atom map: phot, no forward communication
  // the state of each entry's bridge (ES doubles per entry, layout of rec; partner tag 0: none):
  // a pair of two owned atoms holds its one bridge here; a one-sided entry its own copy
  enum { ES = wetbridge::REC_MAX };
  double *es;
  size_t es_cap;
  bool stale;                 // the entries hold bridge states newer than rec
  bigint pairs_ncalls;        // neighbor->ncalls when pairs was built
  void build_pairs();
  std::vector<int> w_ls, w_ln, w_lki, w_fl, w_extra, w_eki, w_count;   // work arrays of build_pairs
  std::vector<int> w_withb, w_seenl;                                        // and sync_records
  std::vector<char> w_seen;
  void sync_records();
  void refresh_hot_owned();
  std::vector<int> act;       // (i, first entry, end) of the owned atoms of the group with entries,
                              // memory order (build_pairs)
  bool scan_all;              // new atoms or liquid written from outside: one pass over all atoms
  std::vector<int> changed;   // the atoms a pair or a lost bridge touched this step (each once,
  int nchanged;               // Hot::pend): finished (bridge liquid, liquid, count) at the step's end
  void reset_step_state(int i);
  // model C's force evaluations, queued by post_force's pair loop and done in batches
  // (structure of arrays; fj < 0: i's side only)
  enum { FBATCH = 64 };
  int fi_[FBATCH], fj_[FBATCH];
  double fdx[FBATCH], fdy[FBATCH], fdz[FBATCH], fr[FBATCH], fV[FBATCH], fD[FBATCH], fR[FBATCH], fvn[FBATCH], fF[FBATCH];
  int nfbuf;
  bool simd;                  // model C forces 4 pairs at a time (AVX2, glibc libmvec's exp and log)
  void flush_forces(double *f0);
  bool narrow;                // list not widened; bridge partners by tag among the ghosts
  double reach_factor;        // (2R + 1.1 D_rup)/(2R) of the largest bridge (default_cutoff_factor)
  void init_ghost_cutoff();
  bigint nformed, nruptured, nlost;   // counts on this proc (cumulative)
  bigint last_vector_step;
  double vector_totals[6];    // compute_vector's totals at last_vector_step (one set per fix)

  int find(int i, int tagj) const;
  template <class M> void append_record(int i, const double *s, int tagj, bool swap);
  void remove_bridge(int i, int k);
  void init_liquid(int i);
  void update_output();
  void reset_dt();
  double default_cutoff_factor() const;
};

}  // namespace LAMMPS_NS

#endif
