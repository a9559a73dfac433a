/* wetbridge: the bridge models of fix wet/bridge, one policy struct each (docs/fix_wet_bridge.md).

   A model says how a bridge forms (its volume from the two particles), how it evolves between
   formation and rupture, where it ruptures and which force it exerts; the fix does the rest (pair
   entries, records, communication, restart). Its per-pair hooks are static and inline: the fix's
   pair loop is a template instantiated once per model (no call per pair through a pointer). Each
   model names the slots of its per-bridge record (every record starts with TAG and V; at most
   REC_MAX doubles) and says what of it goes into restart files (two values, save/load).

   To add a model D: write struct ModelD below (the hooks of ModelA, B or C) and add X(ModelD) to
   WB_MODELS. Equation numbers: M. Wu, PhD thesis, TU Graz 2017 (docs/physics.md). */
#ifndef WETBRIDGE_MODELS_H
#define WETBRIDGE_MODELS_H

#include <algorithm>
#include <cmath>
#include "wet_bridge_kernels.h"

namespace wetbridge {

/* the fix's parameters as the models read them (one step) */
struct Params {
  double sigma, mu, theta, roughness, dt;
  double k3;                 // D_rup^3 / V of (6.13)
  bool capillary, viscous;
  Closure clo;
};

/* one particle of a forming pair, at step start: surface liquid, radius, bridges */
struct Side { double L, R, n; };

enum { REC_TAG = 0, REC_V = 1, REC_MAX = 8 };   // every record: partner tag, V_b; then the model's

/* stage I of models B and C (6.10 with 4.15 / 5.12): V_b0+ R_eff^3 at S = 0 (bridges form at
   contact, 6.2.2 ii), half from each particle, each half capped at L_p/(n_p + 1); the film heights
   (6.7) of p and o as by-products */
inline void stage1_halves(const Params &P, const Side &p, const Side &o, double &cp, double &co,
                          double &hgp, double &hgo) {
  hgp = film_height(p.L, p.R); hgo = film_height(o.L, o.R);
  const double Rlen = std::max(p.R, o.R), Rr = std::min(p.R, o.R) / Rlen;
  const double Reffpo = 2.0 * p.R * o.R / (p.R + o.R);
  const double Sp = 0.0;
  const double V0 = stage1_volume(P.clo, 0.5 * (hgp + hgo) / Rlen, Sp, Rr) * Reffpo * Reffpo * Reffpo;
  cp = std::min(0.5 * V0, p.L / (p.n + 1.0));
  co = std::min(0.5 * V0, o.L / (o.n + 1.0));
}

/* models A and B: V_b fixed at formation; the record caches D_rup^3 (6.13) and the Mikami
   coefficients (6.14) of that volume (D3 < 0: to be computed); forces inline */
struct FixedVolume {
  enum { TAG = REC_TAG, V = REC_V, D3, MA, MP, MQ, NB };
  static const bool fills = false;      // V changes after formation
  static const bool shares = false;     // reads the partner's share L/n (forward comm)
  static const bool batched = false;    // forces queued and done in batches (fix's flush_forces)
  struct Formed {};
  static void refresh(double *s, double V, double Reff, const Params &P) {
    s[D3] = rupture_distance_cubed(V, P.theta);
    if (P.capillary) mikami_coefficients(V, Reff, P.sigma, P.theta, s[MA], s[MP], s[MQ]);
  }
  static double rupture_d3(double *s, double V, double Reff, const Params &P) {
    if (s[D3] < 0.0) refresh(s, V, Reff, P);
    return s[D3];
  }
  static void evolve(double *, double &, double, bool, double, double, const Params &, double &, double &) {}
  static void init(double *s, double V, double Reff, bool, const Formed &, const Params &P) { refresh(s, V, Reff, P); }
  static double force(const double *s, double V, double D, double Reff, double vn, const Params &P) {
    double Fn = 0.0;                                    // > 0 pushes the pair apart
    if (P.capillary) Fn -= mikami_gap(s[MA], s[MP], s[MQ], D, Reff);
    if (P.viscous) Fn += pitois_force(V, D, Reff, P.mu, vn, P.roughness * 2.0 * Reff);
    return Fn;
  }
  static void swap_view(double *) {}                  // the record is symmetric
  static void save(const double *, double out[2]) { out[0] = out[1] = 0.0; }
  static void load(double *r, const double *) { r[D3] = -1.0; }
  static void reset_dt(double *) {}
  static const char *check(const Params &) { return 0; }
};

/* model A (6.5): Shi & McCarthy, each particle giving its own term */
struct ModelA : FixedVolume {
  static const char *name() { return "A"; }
  static const bool needs_closure = false;
  static void form(const Params &, const Side &p, const Side &o, double &cp, double &co, Formed &) {
    shi_mccarthy(p.L, o.L, p.R, o.R, cp, co);
  }
  /* V_b / R^3 of two equal particles with films h+ (the reach of the largest bridge) */
  static double volume_bound(double h, const Closure &) {
    const double Lp = film_to_liquid(h, 1.0);
    double ci, cj;
    shi_mccarthy(Lp, Lp, 1.0, 1.0, ci, cj);
    return ci + cj;
  }
};

/* model B (6.10): the stage-I volume, fixed */
struct ModelB : FixedVolume {
  static const char *name() { return "B"; }
  static const bool needs_closure = true;
  static void form(const Params &P, const Side &p, const Side &o, double &cp, double &co, Formed &) {
    double hgp, hgo;
    stage1_halves(P, p, o, cp, co, hgp, hgo);
  }
  static double volume_bound(double h, const Closure &clo) { return std::min(stage1_volume(clo, h, 0.0, 1.0), film_to_liquid(h, 1.0)); }
};

/* model C: stage I as model B, then the filling ODE (6.11) advanced every step by its exact
   solution over dt+ = dt sigma/(R_eff mu) (6.12), with the mobilities of the closure at formation.
   The record: the mobilities of this particle and of the partner, the step constants of (6.11)
   for the current dt (LS NaN: to be computed), in tag order; forces (from V every step) batched */
struct ModelC {
  enum { TAG = REC_TAG, V = REC_V, PHI_SELF, PHI_OTHER, LS, E, G, EM1, NB };
  static const char *name() { return "C"; }
  static const bool needs_closure = true;
  static const bool fills = true;
  static const bool shares = true;
  static const bool batched = true;
  struct Formed { double phip, phio; };
  static double rupture_d3(double *, double V, double, const Params &P) { return P.k3 * V; }
  /* one step of (6.11) for the bridge seen from i (ifirst: i has the smaller tag) with the
     shares si, sj of the two particles: V updated, di, dj the particles' liquid changes */
  static void evolve(double *s, double &V, double Reff, bool ifirst, double si, double sj, const Params &P,
                     double &di, double &dj) {
    const double phis = s[PHI_SELF], phio = s[PHI_OTHER], a = P.clo.a;
    if (std::isnan(s[LS])) {             // step constants for this dt, in tag order
      const double dtp = P.dt * P.sigma / (Reff * P.mu);
      if (ifirst) filling_coefficients(a, a, phis, phio, dtp, s[LS], s[E], s[G]);
      else filling_coefficients(a, a, phio, phis, dtp, s[LS], s[E], s[G]);
      s[EM1] = std::expm1(s[LS] * dtp);
    }
    if (ifirst) filling_transfer(si, sj, V, a, a, phis, phio, s[LS], s[E], s[EM1], s[G], di, dj);
    else filling_transfer(sj, si, V, a, a, phio, phis, s[LS], s[E], s[EM1], s[G], dj, di);
    V = ifirst ? V - (di + dj) : V - (dj + di);
    s[REC_V] = V;
  }
  /* stage I, and the mobilities (4.18-4.22 / 5.20, 5.23) at formation. Mono: particle 1 is the
     one with less liquid; poly: the smaller one. Lengths over R2 = max(R_p, R_o) */
  static void form(const Params &P, const Side &p, const Side &o, double &cp, double &co, Formed &f) {
    double hgp, hgo;
    stage1_halves(P, p, o, cp, co, hgp, hgo);
    const double Rlen = std::max(p.R, o.R), Rr = std::min(p.R, o.R) / Rlen;
    const bool pfirst = (P.clo.poly && p.R != o.R) ? p.R < o.R : hgp <= hgo;
    double phi1, phi2;
    if (pfirst) { mobilities(P.clo, hgp / Rlen, hgo / Rlen, 0.0, Rr, phi1, phi2); f.phip = phi1; f.phio = phi2; }
    else { mobilities(P.clo, hgo / Rlen, hgp / Rlen, 0.0, Rr, phi1, phi2); f.phio = phi1; f.phip = phi2; }
  }
  static void init(double *s, double, double, bool ifirst, const Formed &f, const Params &) {
    s[PHI_SELF] = ifirst ? f.phip : f.phio; s[PHI_OTHER] = ifirst ? f.phio : f.phip; s[LS] = NAN;
  }
  static double force(const double *, double, double, double, double, const Params &) { return 0.0; }   // batched
  static void swap_view(double *r) { std::swap(r[PHI_SELF], r[PHI_OTHER]); }
  static void save(const double *r, double out[2]) { out[0] = r[PHI_SELF]; out[1] = r[PHI_OTHER]; }
  static void load(double *r, const double *in) { r[PHI_SELF] = in[0]; r[PHI_OTHER] = in[1]; r[LS] = NAN; }
  static void reset_dt(double *r) { r[LS] = NAN; }
  /* fixed point of (6.11), D.3, for two equal films h+, T = 2 L: V_b / R^3 */
  static double volume_bound(double h, const Closure &clo) {
    double phi1, phi2;
    mobilities(clo, h, h, 0.0, 1.0, phi1, phi2);
    const double phi = std::max(phi1, phi2);
    return 2.0 * film_to_liquid(h, 1.0) * phi / (1.0 + phi);
  }
  static const char *check(const Params &P) {
    if (P.sigma <= 0.0 || P.mu <= 0.0 || P.clo.a <= 0.0)
      return "fix wet/bridge: model C needs surface_tension > 0, viscosity > 0 (t_ref = R mu/sigma) and closure a > 0";
    return 0;
  }
};

/* the registry: every model the fix offers (keyword model NAME) */
#define WB_MODELS(X) X(ModelA) X(ModelB) X(ModelC)

}  // namespace wetbridge

#endif
