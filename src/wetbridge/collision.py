"""Collision dynamics of two wet particles (thesis 4.5.2, 6.3; eqs. 4.25-4.29, 6.20-6.21; docs/physics.md §8).

Both analyses integrate the normal relative motion of two equal spheres joined by a liquid
bridge with :func:`scipy.integrate.solve_ivp` (:func:`integrate_gap`, a generic 1-D
``mass x'' = F(t, x, x')`` with contact / rupture / capture events).

Inertia
-------
Two equal spheres of mass m = 4/3 pi R^3 rho_p, the bridge force F acting equal and opposite on
each: the full gap D obeys ``(m/2) D'' = F`` (reduced mass m/2), which is the same as
``m S'' = F`` for the half gap S = D/2 (one particle's displacement). So

* (4.29) written in S with "m the mass of one particle" is exactly the two-body motion (we
  keep it as printed, in S);
* (6.20-6.21) written in D with m the mass of one particle would double the inertia. We use
  the REDUCED MASS m/2 for D by default (``inertia="reduced"``); ``inertia="single"`` gives
  the thesis's literal m.

Approach with lubrication (4.25-4.29)
-------------------------------------
With t+ = t/t_ref (t_ref = R mu_l/sigma), S+ = S/R and the velocity in u_ref = sigma/mu_l,
(4.29) becomes, after dividing by sigma R,

    4/3 pi t_acc+ S+'' = -2 pi X_v - 3/2 pi X_v^2 S+'/S+,   X_v = 1 - 1/sqrt(1 + 2 V_b+/(pi S+^2)),

S+(0) = 0.1, S+'(0) = 0: only t_acc+ (4.23) and V_b+ matter. Printed, 4.29 has ``+2 pi R sigma
X_v`` on the side of ``m S''``; the capillary force is attractive (it closes the gap), so it
enters with a minus sign for S. X_v uses S as printed in 4.27 (Pitois writes it with the
full gap). The viscous force diverges as 1/S, so with it the surfaces never touch: "contact"
is S+ = ``S_contact_plus`` (default 1e-3, a roughness of 0.1 % of R). Without viscous forces
the particles touch at S = 0 with a finite speed.

Binary wet collision (6.20-6.21 with errata)
--------------------------------------------
D(0) = D_rup (Lian, 6.13), D'(0) = -u_t (approach at the terminal velocity), forces of
:mod:`wetbridge.forces`: capillary = Mikami (6.14 with the ln erratum: exp(A D+ + B) + C, as
in 6.14, not 6.21's "exp(A (D/R)^B)"), viscous = Pitois (6.15-6.16) with the v_n/D factor
that 6.21 drops, D clipped at h_eps = 0.05 d_p. At D = 0 the particles rebound with the dry
restitution coefficient e (Table 6.2: 0.9; instantaneous, v -> -e v). After the rebound the
outcome is **rupture** (D reaches D_rup while separating: the bridge breaks, the liquid goes
back in equal halves) or **capture** (the relative velocity reaches zero inside the bridge).
Parameters: Table 6.2 (d_p = 145 um, rho_p = 1600, v_t = 0.5 m/s, g = 9.81) with
sigma = Bo d_p^2 rho_p g/6 and mu_l = BoCa d_p^2 rho_p g/(6 v_t). Bridge volume models:

* A: Shi & McCarthy (6.5) with the liquid of a film h0+ on each particle (6.6);
* B: V_b+ = 10.5 (h0+)^1.5 (6.10, separation neglected), from the published mono closure;
* C: the filling model (6.11) from V_b0+ of model B at t = 0, L_i0+ = L(h0+) - V_b0+/2,
  a and phi_m of the published mono closure (at S = 0, extrapolated below h0+ = 0.04),
  t_ref = d_p mu_l/(2 sigma) (6.12); V_b(t) from :func:`wetbridge.filling.analytic_two_particle`;
  D_rup follows V_b(t);
* C_inf: model C's long-time limit (6.17 = D.3), the "maximum bridge volume" of §6.3.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from .io import save_figure, write_csv
from .schema_defaults import stage_defaults

MODELS = ("A", "B", "C", "C_inf")

#: figure style per bridge model: (colour, marker, line width); widths fall A -> C_inf so that
#: models with (nearly) the same curve, e.g. B and C for thin films, stay visible on top of each other
MODEL_STYLE = {"A": ("tab:blue", "o", 3.0), "B": ("tab:orange", "s", 2.2), "C": ("tab:green", "^", 1.4),
               "C_inf": ("tab:red", "v", 0.9)}

#: Table 6.2
TABLE_6_2 = {"d_p": 1.45e-4, "rho_p": 1600.0, "g": 9.81, "v_t": 0.5, "restitution": 0.9, "h_eps_over_dp": 0.05}

#: defaults of the analysis.collisions settings (workflow/schemas/analysis.schema.yaml)
COLLISION_DEFAULTS = stage_defaults("analysis", "collisions")


class CollisionError(ValueError):
    """Invalid input to a collision computation (names the quantity and the allowed range)."""


def _pos(name, value, hi=None):
    if not (np.isfinite(value) and value > 0) or (hi is not None and value > hi):
        rng = f"0 < {name} <= {hi}" if hi is not None else f"{name} > 0"
        raise CollisionError(f"{name} must satisfy {rng}, got {value}")


# ----------------------------------------------------------------------------- integrator
@dataclass
class Trajectory:
    """Result of :func:`integrate_gap`: samples, events and outcome.

    ``events`` is a list of (name, t, x, v) with name in contact/rebound/rupture/capture;
    ``outcome`` is the last of contact (no restitution), rupture, capture or "none" (t_end).
    ``segments`` holds the solve_ivp solutions (dense output) between events.
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    phase: np.ndarray
    events: list = field(default_factory=list)
    outcome: str = "none"
    segments: list = field(default_factory=list)

    def event(self, name):
        for e in self.events:
            if e[0] == name:
                return e
        return None


def integrate_gap(mass, force, x0, v0, t_end, *, x_contact=0.0, restitution=None, rupture=None,
                  x_scale=1.0, v_scale=1.0, rtol=1e-9, method="LSODA", max_step=np.inf, samples=300,
                  max_rebounds=1):
    """Integrate ``mass x'' = force(t, x, v)`` from (x0, v0) with events (generic, any units).

    * contact: x falls to ``x_contact``. Without ``restitution`` the run ends there
      (outcome "contact"); with it, v -> -restitution v ("rebound") and the separation phase
      starts (at most ``max_rebounds`` rebounds).
    * rupture (separation phase only): x rises to ``rupture(t)`` (a callable), outcome "rupture".
    * capture (separation phase only): v falls to 0 before rupture, outcome "capture". With
      ``max_rebounds`` > 1 the bridge then pulls the pair together again (a new approach phase,
      contact, rebound, ...) until t_end, a rupture or the last rebound; once a capture happens
      within 1e-9 x_scale of contact the pair rests there ("rest") until t_end. ``outcome``
      stays that of the first separation (the events list has them all).

    The returned samples are the solver's steps plus ``samples`` linearly and ``samples``
    geometrically spaced points per segment from its dense output (for plots on log axes).
    """
    _pos("mass", mass)
    if not (t_end > 0):
        raise CollisionError(f"end time t_end must be > 0, got {t_end}")
    atol = [1e-12 * x_scale, 1e-12 * v_scale]

    def rhs(t, y):
        return [y[1], force(t, y[0], y[1]) / mass]

    def ev_contact(t, y):
        return y[0] - x_contact

    ev_contact.terminal, ev_contact.direction = True, -1

    def ev_rupture(t, y):
        return y[0] - rupture(t)

    ev_rupture.terminal, ev_rupture.direction = True, 1

    def ev_capture(t, y):
        return y[1]

    ev_capture.terminal, ev_capture.direction = True, -1

    ts, xs, vs, ph, events, segs = [], [], [], [], [], []
    t0, y0, phase, outcome = 0.0, [float(x0), float(v0)], "approach", "none"
    rebounds, first = 0, None
    while True:
        evs = [ev_contact] if phase == "approach" else [ev_capture] + ([ev_rupture] if rupture else [])
        sol = solve_ivp(rhs, (t0, t_end), y0, method=method, events=evs, dense_output=True,
                        rtol=rtol, atol=atol, max_step=max_step)
        if sol.status == -1:
            raise RuntimeError(f"collision ODE failed: {sol.message}")
        segs.append(sol)
        ta, tb = sol.t[0], sol.t[-1]
        tt = sol.t
        if samples and tb > ta:
            tt = np.unique(np.concatenate([sol.t, np.linspace(ta, tb, samples),
                                           ta + np.geomspace(1e-6 * (tb - ta), tb - ta, samples)]))
            tt = tt[(tt >= ta) & (tt <= tb)]
        yy = sol.sol(tt) if tt is not sol.t else sol.y
        yy[:, 0], yy[:, -1] = sol.y[:, 0], sol.y[:, -1]
        ts.append(tt), xs.append(yy[0]), vs.append(yy[1]), ph.append(np.full(tt.size, phase))
        hit = [(te[0], ev.__name__, ye[0]) for ev, te, ye in zip(evs, sol.t_events, sol.y_events) if te.size]
        if not hit:
            break
        te, name, ye = min(hit)
        if name == "ev_contact":
            events.append(("contact", te, ye[0], ye[1]))
            if restitution is None or rebounds >= max_rebounds:
                outcome = "contact" if restitution is None else outcome
                break
            t0, y0, phase = te, [x_contact, -restitution * ye[1]], "separation"
            rebounds += 1
            events.append(("rebound", te, x_contact, y0[1]))
            continue
        outcome = "rupture" if name == "ev_rupture" else "capture"
        first = outcome if first is None else first
        events.append((outcome, te, ye[0], ye[1]))
        if outcome == "capture" and rebounds < max_rebounds and te < t_end:
            if ye[0] - x_contact > 1e-9 * x_scale:
                t0, y0, phase = te, [ye[0], 0.0], "approach"
                continue
            # the bounces have died out: the pair rests in contact until t_end
            events.append(("rest", te, x_contact, 0.0))
            ts.append(np.array([te, t_end])), xs.append(np.full(2, float(x_contact)))
            vs.append(np.zeros(2)), ph.append(np.full(2, "rest"))
        break
    return Trajectory(np.concatenate(ts), np.concatenate(xs), np.concatenate(vs), np.concatenate(ph),
                      events, first or outcome, segs)


# ----------------------------------------------------------------------------- approach (4.25-4.29)
def approach_rhs_terms(S_plus, v_plus, Vb_plus, viscous=True):
    """Dimensionless forces of (4.29) divided by sigma R, in +S direction (S+ > 0).

    Returns (capillary, viscous): -2 pi X_v and -3/2 pi X_v^2 v+/S+ (0 if not ``viscous``).
    """
    from .forces import pitois_xv

    X = pitois_xv(Vb_plus, S_plus, 1.0)
    return -2.0 * math.pi * X, (-1.5 * math.pi * X**2 * v_plus / S_plus if viscous else 0.0)


def approach(t_acc_plus, Vb_plus=0.1, S0_plus=0.1, viscous=True, S_contact_plus=1e-3, t_end_plus=None):
    """Approach of two wetted particles from rest (4.29), dimensionless (module docstring).

    Returns a :class:`Trajectory` in (t+, S+, dS+/dt+). The impact speed is ``-v`` at the
    contact event (in u_ref); contact is S+ = ``S_contact_plus`` with viscous forces, S+ = 0
    without.
    """
    _pos("t_acc_plus", t_acc_plus)
    _pos("Vb_plus", Vb_plus)
    _pos("S0_plus", S0_plus)
    _pos("S_contact_plus", S_contact_plus, hi=S0_plus)
    mass = 4.0 / 3.0 * math.pi * t_acc_plus
    # time to contact under the capillary force at contact (2 pi) alone: a lower bound
    t_free = math.sqrt(2.0 * S0_plus * mass / (2.0 * math.pi * (1 - 1 / math.sqrt(1 + 2 * Vb_plus / (math.pi * S0_plus**2)))))
    if t_end_plus is None:
        t_end_plus = 50.0 * (t_free + 1.0) + 10.0 * math.log(S0_plus / S_contact_plus)

    def force(t, S, v):
        cap, vis = approach_rhs_terms(max(S, 1e-9 * S0_plus), v, Vb_plus, viscous)
        return cap + vis

    # with viscous forces the problem is stiff for small t_acc+ (velocity relaxes in ~t_acc+)
    return integrate_gap(mass, force, S0_plus, 0.0, t_end_plus, x_contact=S_contact_plus if viscous else 0.0,
                         x_scale=S0_plus, v_scale=1e-3, method="LSODA" if viscous else "DOP853")


# ----------------------------------------------------------------------------- binary collision (6.20-6.21)
@dataclass(frozen=True)
class PairParameters:
    """Dimensional parameters of a Table 6.2 pair for given Bo and BoCa."""

    Bo: float
    BoCa: float
    d_p: float
    rho_p: float
    g: float
    v_t: float
    h_eps: float
    inertia: str = "reduced"

    @property
    def R(self):
        return 0.5 * self.d_p

    @property
    def sigma(self):
        """sigma = Bo d_p^2 rho_p g/6 (Bo of 6.2.1)."""
        return self.Bo * self.d_p**2 * self.rho_p * self.g / 6.0

    @property
    def mu_l(self):
        """mu_l = BoCa d_p^2 rho_p g/(6 v_t) (BoCa of 6.2.1)."""
        return self.BoCa * self.d_p**2 * self.rho_p * self.g / (6.0 * self.v_t)

    @property
    def Ca(self):
        return self.mu_l * self.v_t / self.sigma

    @property
    def particle_mass(self):
        return 4.0 / 3.0 * math.pi * self.R**3 * self.rho_p

    @property
    def mass(self):
        """Inertia of the gap coordinate D: m/2 (reduced mass) or m (the thesis's literal m)."""
        return 0.5 * self.particle_mass if self.inertia == "reduced" else self.particle_mass

    @property
    def t_ref(self):
        """t_ref = d_p mu_l/(2 sigma) (6.12)."""
        return self.d_p * self.mu_l / (2.0 * self.sigma)

    @property
    def force_scale(self):
        """2 pi sigma R (the normalisation of Fig. 6.2)."""
        return 2.0 * math.pi * self.sigma * self.R


def pair_parameters(Bo, BoCa, inertia="reduced", **table):
    """:class:`PairParameters` from Bo, BoCa and Table 6.2 (overrides via keywords of TABLE_6_2)."""
    _pos("Bo", Bo)
    _pos("BoCa", BoCa)
    if inertia not in ("reduced", "single"):
        raise CollisionError(f"inertia must be 'reduced' or 'single', got {inertia!r}")
    p = {**TABLE_6_2, **table}
    for k in ("d_p", "rho_p", "g", "v_t", "h_eps_over_dp"):
        _pos(k, p[k])
    return PairParameters(Bo, BoCa, p["d_p"], p["rho_p"], p["g"], p["v_t"], p["h_eps_over_dp"] * p["d_p"], inertia)


def bridge_volume_model(model, h0_plus, t_ref=1.0):
    """V_b+(t) = V_b/R^3 of model A, B, C or C_inf for a film h0+ on both particles.

    Returns a callable of the dimensional time t (s) (t_ref in s, only used by model C).
    """
    from . import closures
    from .filling import analytic_two_particle, long_time_limit
    from .geometry import shi_mccarthy_volume
    from .scaling import film_to_liquid

    _pos("h0_plus", h0_plus, hi=0.2)
    if model not in MODELS:
        raise CollisionError(f"bridge model must be one of {MODELS}, got {model!r}")
    L = film_to_liquid(h0_plus)
    if model == "A":
        v = float(shi_mccarthy_volume(L, L, 1.0, 1.0))
        return lambda t: v
    clo = closures.published("mono")
    vb0 = float(clo.model_b_volume(h0_plus, check="ignore"))
    if model == "B":
        return lambda t: vb0
    phi1, phi2 = (float(p) for p in clo.mobilities(h0_plus, h0_plus, 0.0, check="ignore"))
    a = float(np.atleast_1d(clo.a)[0])
    L0 = L - 0.5 * vb0
    if model == "C_inf":
        v = float(long_time_limit(L0, L0, vb0, a, a, phi1, phi2)[2])
        return lambda t: v
    return lambda t: float(analytic_two_particle(max(t, 0.0) / t_ref, L0, L0, vb0, a, a, phi1, phi2)[2])


def bridge_forces(p: PairParameters, Vb_plus, D, v, theta=0.0):
    """(F_cap, F_vis) in N, ATTRACTIVE positive (wetbridge.forces convention); v = dD/dt."""
    from .forces import mikami_force, pitois_force

    Vb = Vb_plus * p.R**3
    return (float(mikami_force(Vb, D, p.R, p.sigma, theta)),
            float(pitois_force(Vb, D, p.R, p.mu_l, -v, p.h_eps)))


def _forces_vec(p: PairParameters, Vb_plus, D, v, theta=0.0):
    """Vectorised :func:`bridge_forces` over arrays (N, attractive positive)."""
    from .forces import mikami_force, pitois_force

    Vb = np.asarray(Vb_plus, float) * p.R**3
    return (np.asarray(mikami_force(Vb, D, p.R, p.sigma, theta)),
            np.asarray(pitois_force(Vb, D, p.R, p.mu_l, -np.asarray(v, float), p.h_eps)))


def binary_collision(model, h0_plus, Bo=200.0, BoCa=90.0, restitution=0.9, inertia="reduced", theta=0.0,
                     viscous=True, t_end=None, max_rebounds=1, **table):
    """Binary wet collision (6.20-6.21 with errata, module docstring) for one bridge model.

    ``viscous=False`` drops the Pitois force (capillary only); 6.21 as printed, without
    v_n/D, evaluates in SI units to a force ~1e-4 of the capillary one, i.e. practically this.

    Returns (trajectory, params, Vb_plus_of_t, D_rup_of_t); the trajectory is dimensional
    (t [s], D [m], dD/dt [m/s]). ``t_end`` [s] (default: long enough for the first outcome) and
    ``max_rebounds`` (> 1: after a capture the pair approaches and rebounds again, e.g. to follow
    a DEM run to its end) go to :func:`integrate_gap`.
    """
    from .forces import rupture_distance

    p = pair_parameters(Bo, BoCa, inertia, **table)
    vb = bridge_volume_model(model, h0_plus, p.t_ref)

    def d_rup(t):
        return float(rupture_distance(vb(t) * p.R**3, theta))

    def force(t, D, v):
        Fc, Fv = bridge_forces(p, vb(t), D, v, theta)
        return -(Fc + Fv) if viscous else -Fc

    D0 = d_rup(0.0)
    t_end = 200.0 * D0 / p.v_t + 50.0 * p.t_ref if t_end is None else float(t_end)
    traj = integrate_gap(p.mass, force, D0, -p.v_t, t_end, x_contact=0.0, restitution=restitution,
                         rupture=d_rup, x_scale=p.R, v_scale=p.v_t, max_rebounds=max_rebounds)
    return traj, p, vb, d_rup


# ----------------------------------------------------------------------------- analysis
def _settings(settings):
    s = {**COLLISION_DEFAULTS, **(settings or {})}
    for m in s["models"]:
        if m not in MODELS:
            raise CollisionError(f"analysis.collisions.models: {m!r} is not one of {MODELS}")
    return s


def approach_table(s):
    """Long table of the approach runs (4.26-4.27) for the liquids in ``s`` (with/without viscous)."""
    from .timescales import LIQUIDS, reynolds, t_acc_plus

    rows = []
    R = 0.5 * s["approach_d_p_m"]
    for key in s["approach_liquids"]:
        lq = LIQUIDS[key]
        tacc = float(t_acc_plus(R, s["approach_rho_p"], lq.sigma, lq.mu_l))
        Re = float(reynolds(R, lq.mu_l, lq.sigma, lq.rho_l))
        for viscous in (True, False):
            tr = approach(tacc, s["approach_Vb_plus"], 0.1, viscous, s["approach_S_contact_plus"])
            ev = tr.event("contact")
            t_c, u_imp = (ev[1], -ev[3]) if ev else (np.nan, np.nan)
            u = -tr.v
            rows.append(pd.DataFrame({
                "liquid": key, "viscous": viscous, "R_m": R, "rho_p": s["approach_rho_p"], "Vb_plus": s["approach_Vb_plus"],
                "t_acc_plus": tacc, "Re": Re, "t_plus": tr.t, "S_plus": tr.x, "u_over_uref": u + 0.0,
                "t_contact_plus": t_c, "u_impact_over_uref": u_imp, "u_max_over_uref": float(np.max(u)),
            }))
    return pd.concat(rows, ignore_index=True)


def collision_table(s):
    """Long table of the binary collisions (Figs. 6.1-6.2) for every h0+ and model in ``s``."""
    rows = []
    for h0 in s["h0_plus"]:
        for model in s["models"]:
            tr, p, vb, d_rup = binary_collision(model, h0, s["Bo"], s["BoCa"], s["restitution"], s["inertia"])
            Vb = np.array([vb(t) for t in tr.t])
            F = np.column_stack(_forces_vec(p, Vb, tr.x, tr.v))
            ev = tr.event("contact")
            rows.append(pd.DataFrame({
                "h0_plus": h0, "model": model, "Bo": s["Bo"], "BoCa": s["BoCa"], "Ca": p.Ca, "inertia": s["inertia"],
                "sigma_N_m": p.sigma, "mu_l_Pa_s": p.mu_l, "t_s": tr.t, "t_over_tref": tr.t / p.t_ref,
                "t_ut_over_R": tr.t * p.v_t / p.R,
                "phase": tr.phase, "D_plus": tr.x / p.R, "v_over_ut": tr.v / p.v_t, "Vb_plus": Vb,
                "D_rup_plus": [d_rup(t) / p.R for t in tr.t],
                "F_cap_plus": F[:, 0] / p.force_scale, "F_vis_plus": F[:, 1] / p.force_scale,
                "v_impact_over_ut": -ev[3] / p.v_t if ev else np.nan, "outcome": tr.outcome,
            }))
    return pd.concat(rows, ignore_index=True)


def analysis_collisions(settings, outdir):
    """approach.csv, binary_collision.csv and Figs. 4.26, 4.27, 6.1, 6.2 (PRODUCT_OUTPUTS["collisions"])."""
    from .io import pyplot

    plt = pyplot()

    s = _settings(settings)
    outdir = Path(outdir)
    ap = approach_table(s)
    bc = collision_table(s)
    write_csv(outdir / "approach.csv", ap)
    write_csv(outdir / "binary_collision.csv", bc)
    figs = outdir / "figures"

    for fname, col, ylab in (("fig4_26_approach_distance.png", "S_plus", "S+ = S/R"),
                             ("fig4_27_approach_velocity.png", "u_over_uref", "-dS/dt / u_ref")):
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for i, (key, g) in enumerate(ap.groupby("liquid", sort=False)):
            for viscous, gg in g.groupby("viscous"):
                t = gg["t_plus"].to_numpy()
                # without viscous force: wide and translucent underneath (for water the two nearly coincide)
                style = {"ls": "-", "lw": 1.2, "zorder": 3} if viscous else {"ls": "-", "lw": 5, "alpha": 0.3, "zorder": 1}
                ax.plot(t[1:], gg[col].to_numpy()[1:], color=f"C{i}", marker="os"[i % 2], ms=4, mfc="none",
                        markevery=max(1, t.size // 12), **style,
                        label=f"{key}, {'with' if viscous else 'without'} viscous force")
            ax.axvline(g["t_acc_plus"].iloc[0], color=f"C{i}", lw=0.7, ls=":", label=f"t_acc+ {key}")
        ax.set_xscale("log")
        ax.set_xlim(left=1e-5)
        if col == "u_over_uref":
            ax.set_yscale("log")
        ax.set_xlabel("t+ = t/t_ref")
        ax.set_ylabel(ylab)
        ax.set_title(f"Fig. {'4.26' if col == 'S_plus' else '4.27'}: approach, d_p = {s['approach_d_p_m'] * 1e6:g} um, "
                     f"rho_p = {s['approach_rho_p']:g}, V_b+ = {s['approach_Vb_plus']:g}", fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
        save_figure(fig, figs / fname)

    h0s = list(dict.fromkeys(bc["h0_plus"]))
    fig, axes = plt.subplots(len(h0s), 2, figsize=(10, 3.6 * len(h0s)), squeeze=False)
    for r, h0 in enumerate(h0s):
        for i, (model, g) in enumerate(bc[bc["h0_plus"] == h0].groupby("model", sort=False)):
            t = g["t_ut_over_R"].to_numpy()
            lab = f"model {model} ({g['outcome'].iloc[0]})"
            color, marker, lw = MODEL_STYLE.get(model, (f"C{i}", "x", 1.0))
            st = {"color": color, "lw": lw, "marker": marker, "ms": 4, "mfc": "none",
                  "markevery": max(1, t.size // 10), "zorder": 2 + i, "label": lab}
            axes[r, 0].plot(t, g["v_over_ut"], **st)
            axes[r, 1].plot(t, g["D_plus"], **st)
        axes[r, 0].set_ylabel("dD/dt / u_t")
        axes[r, 1].set_ylabel("D/R")
        for ax in axes[r]:
            ax.set_xlabel("t u_t / R")
            ax.set_title(f"h0+ = {h0}, Bo = {s['Bo']:g}, BoCa = {s['BoCa']:g}", fontsize=9)
            ax.grid(True, alpha=0.3)
        axes[r, 0].legend(fontsize=7)
    fig.suptitle("Fig. 6.1: binary wet collision (start at D_rup with -u_t; rebound e = %g)" % s["restitution"], fontsize=10)
    fig.tight_layout()
    save_figure(fig, figs / "fig6_1_binary_collision.png")

    fig, axes = plt.subplots(1, len(h0s), figsize=(5.5 * len(h0s), 4.2), squeeze=False)
    for c, h0 in enumerate(h0s):
        ax = axes[0, c]
        for i, (model, g) in enumerate(bc[bc["h0_plus"] == h0].groupby("model", sort=False)):
            a = g[g["phase"] == "approach"]
            color, marker, lw = MODEL_STYLE.get(model, (f"C{i}", "x", 1.0))
            st = {"color": color, "lw": lw, "marker": marker, "ms": 4, "mfc": "none",
                  "markevery": max(1, len(a) // 8), "zorder": 2 + i}
            ax.plot(a["D_plus"], a["F_cap_plus"], "-", label=f"{model}: capillary", **st)
            ax.plot(a["D_plus"], a["F_vis_plus"], "--", label=f"{model}: viscous (approach)", **st)
            ax.axvline(a["D_rup_plus"].iloc[0], color=color, lw=0.8, ls=":")
        ax.set_xlabel("D/R")
        ax.set_ylabel("force / (2 pi sigma R), attractive > 0")
        ax.set_title(f"h0+ = {h0}, Bo = {s['Bo']:g}, BoCa = {s['BoCa']:g} (dotted: D_rup)", fontsize=9)
        ax.legend(fontsize=6)
        ax.grid(True, alpha=0.3)
    fig.suptitle("Fig. 6.2: bridge forces along the approach", fontsize=10)
    fig.tight_layout()
    save_figure(fig, figs / "fig6_2_bridge_forces.png")

