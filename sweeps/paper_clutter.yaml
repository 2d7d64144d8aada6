# A sweep spec for `hyperik sweep sweeps/paper_clutter.yaml` (schema: drake_hyperik/reach/sweep.py).
# Scenario files: bundled names or paths relative to this file.
scenarios: [fig12_three_spheres, fig12_four_spheres, fig13_mixed, fig14_cylinders_cones,
            fig15_cylinder_links, fig16_duct, fig17_frame]
# Seeds: target i of seed s is solved with the random seed s * 1000 + i (as `hyperik compare`).
seeds: [0, 1, 2, 3, 4]
# method/solver pairs: penalty/nelder-mead (the paper's Eq. 6), constraint/snopt, constraint/ipopt.
methods: [penalty/nelder-mead, constraint/snopt, constraint/ipopt]
# Optional overrides of every scenario's solver section (0: keep the scenario's own).
max_attempts: 0
time_budget_s: 0
