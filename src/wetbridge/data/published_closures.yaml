# Published bridge-filling closures of M. Wu's thesis (TU Graz 2017), docs/physics.md §6.
# One entry per kind; each entry has exactly the closure-file format of
# results/closures/closures.yaml (see wetbridge.closures).  With s = S+/h0+, R_r = R1/R2,
# dh = h2+ - h1+ (particle 1 = less liquid / the smaller particle):
#   stage1:           V_b0+        = R_r^m (h0+)^n (c0 + c1 s + c2 s^2)
#   stage1_geometric: V_b0+/V_bg+  = R_r^m (h0+)^n (c0 + c1 s + c2 s^2)   (V_bg+ = type II volume)
#   mobility:         phi_mi       = coeff R_r^m (h0+)^n (1 + k s) + dh_coeff dh
mono:
  kind: mono
  source: "Wu, Radl & Khinast, AIChE J. 62 (2016) 1877 = thesis ch. 4: eqs. 4.15 (stage I, K_V1), 4.17 (K_V2), 4.18-4.22 (mobility), a_i = 0.025 (sec. 4.4.2)"
  a: 0.025
  # h0+ and S+/h0+ ranges of the chapter-4 DNS; 4.15 is stated for S+/h0+ < 0.7
  validity: {h0_plus: [0.04, 0.1], S_over_h0: [0.0, 0.7], R_r: [1.0, 1.0]}
  stage1: {m: 0.0, n: 1.5, c0: 10.5, c1: -8.0, c2: 0.0}
  # 4.16-4.17: K_V2 = V_b0+/(V_bgII+ (h0+)^0.2) = 0.7 s + 2.2
  stage1_geometric: {m: 0.0, n: 0.2, c0: 2.2, c1: 0.7, c2: 0.0}
  # phi_m = (phi_m1 + phi_m2)/2 = 5 h0+ (1 - 0.32 s) (4.19, 4.22); |phi_m1 - phi_m2| = 2.9 |h1+ - h2+| (4.20)
  mobility:
    particle1: {coeff: 5.0, m: 0.0, n: 1.0, k: -0.32, dh_coeff: 1.45}
    particle2: {coeff: 5.0, m: 0.0, n: 1.0, k: -0.32, dh_coeff: -1.45}
  uncertainty: {}
poly:
  kind: poly
  source: "Wu, Radl & Khinast, Powder Technol. 309 (2017) 95 = thesis ch. 5: eqs. 5.12 (stage I, ~8%), 5.16 (V_b0/V_bg), 5.20, 5.23 (mobility, ~13%), a_i = 0.01 (sec. 5.4.2)"
  a: 0.01
  # h0+ 0.04-0.1 and R_r 0.45-0.95 as in Figs. 5.6-5.11; chapter 5 states no S bound, the
  # chapter-4 bound S+/h0+ < 0.7 is used.  h0+, S+ over R2; volumes over R_eff^3 (5.2).
  validity: {h0_plus: [0.04, 0.1], S_over_h0: [0.0, 0.7], R_r: [0.45, 0.95]}
  stage1: {m: -1.25, n: 2.15, c0: 50.8, c1: -8.2, c2: 0.0}
  # 5.16: V_b0+/V_bg+ = R_r^0.4 (h0+)^0.2 (1.4 s^2 + 2.4)
  stage1_geometric: {m: 0.4, n: 0.2, c0: 2.4, c1: 0.0, c2: 1.4}
  # 5.20, 5.23 (equal films h1 = h2 in chapter 5: no dh term)
  mobility:
    particle1: {coeff: 100.0, m: -2.0, n: 2.0, k: -0.48, dh_coeff: 0.0}
    particle2: {coeff: 100.0, m: 0.62, n: 2.0, k: -0.48, dh_coeff: 0.0}
  uncertainty: {}
