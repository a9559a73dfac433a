# The filling-model fits the thesis shows for single DNS cases (M. Wu, TU Graz 2017), for the
# comparison columns of results/closures/case_fits.csv (wetbridge.fitting.tables.figure_fit):
# a case whose scene (R_r = R1/R2, h1+, h2+, S+ over R2) equals one of these within 1e-9 gets
# the figure's phi_m1, phi_m2 and the filling rate a the thesis fitted them with (the label is text,
# "Fig. 4.10", so that a CSV reader keeps it a string).
# Chapter 4 (a = 0.025, sec. 4.4.1): Figs. 4.10, 4.11, 4.13; chapter 5 (a = 0.01, sec. 5.4.2): Fig. 5.8.
- {figure: "Fig. 4.10", R_r: 1.0, h1: 0.07, h2: 0.10, S: 0.0, phi_m1: 0.49, phi_m2: 0.38, a: 0.025}
- {figure: "Fig. 4.11", R_r: 1.0, h1: 0.09, h2: 0.10, S: 0.0, phi_m1: 0.45, phi_m2: 0.43, a: 0.025}
- {figure: "Fig. 4.13", R_r: 1.0, h1: 0.09, h2: 0.10, S: 0.045, phi_m1: 0.42, phi_m2: 0.39, a: 0.025}
- {figure: "Fig. 5.8a", R_r: 0.65, h1: 0.06, h2: 0.06, S: 0.018, phi_m1: 0.66, phi_m2: 0.22, a: 0.01}
- {figure: "Fig. 5.8b", R_r: 0.85, h1: 0.04, h2: 0.04, S: 0.012, phi_m1: 0.20, phi_m2: 0.14, a: 0.01}
