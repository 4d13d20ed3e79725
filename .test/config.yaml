# A tiny version of config.yaml for CI: two or three cases per grid, 30 ms runs.
# Run with:  snakemake -j2 --configfile .test/config.yaml  (it replaces the grids of config.yaml)
variants: [consistent, paper]
params: {}
solver:
  duration: 0.03
  settle: 0.01
  sample_rate: 20000
  method: dop853
  rtol: 1.0e-7
  max_steps: 200000
studies:
  validation:
    base: {speed: 3000, load: 20, gravity: 1}
    solver: {duration: 0.04, settle: 0.01}
  gravity:
    base: {speed: 3000, load: 20}
    grid: {gravity: [0.2, 1, 5]}
  load_speed:
    base: {gravity: 1}
    grid: {load: [10, 40], speed: [1000, 3000]}
  mass_out:
    base: {speed: 3000, load: 20, gravity: 1}
    grid: {m_out: [5, 15]}
  mass_in:
    base: {speed: 3000, load: 20, gravity: 1}
    grid: {m_in: [5, 15]}
  clearance:
    grid: {clearance: [C2, C4], load: [30, 300], speed: [3000]}
  defects:
    base: {speed: 3000, load: 200, defect_depth: 2.0e-4}
    solver: {duration: 0.06, settle: 0.01, sample_rate: 50000}
    grid: {defect: [none, outer], defect_width: [1.0e-3]}
  cage:
    base: {pocket_clearance: 2.0e-4, cage_clearance: 5.0e-5}
    solver: {duration: 0.03, settle: 0.005}
    grid: {cage_guidance: [roller, outer_land], speed: [3000], load: [200]}
  skidding:
    grid: {load: [10, 1000], speed: [3000], oil_temperature: [40, 100]}
causes:
  - name: reference
    description: the validation case
  - name: zero_start
    description: start from rest with no settling
    solver: {initial: zero, settle: 0.0}
  - name: budget
    description: a step budget far too small, to exercise a recorded divergence
    solver: {max_steps: 2500}
measured: null
fig_window: 0.01
ablation:
  base: {speed: 3000, load: 20, gravity: 1}
  solver: {duration: 0.03, settle: 0.0, method: rk4, h: 2.0e-7}
  kinds: [baseline, single]
  window: 0.01
  resolution:
    tighter: [10]
    second: {method: dop853, rtol: 1.0e-7, max_step: 2.0e-6}
    max_steps: 1000000
    margin: 0.01
    min_duration: 0.02
    closest: 1
    ode45:
      cases: [consistent]
      method: dp54
      rtol: 1.0e-3
      atol: {spin_angle: 1.0e-6, angle: 1.0e-6, displacement: 1.0e-6, spin_speed: 1.0e-6,
             angular_speed: 1.0e-6, velocity: 1.0e-6}
      duration: 0.02
  # Tables 2-3 and the gravity grid under the reading the ablation selects (one or two points each)
  under:
    grids: {m_out: [5, 15], m_in: [15], gravity: [5]}
# Ensembles (issue 23): two members of two cases, 30 ms each, one case an ablation reading
ensemble:
  members: 2
  perturb: 1.0e-6
  seed: 1
  base: {speed: 3000, load: 20, gravity: 1}
  solver: {duration: 0.03, settle: 0.0, max_steps: 1000000}
  window: 0.01
  cases:
    - {name: consistent}
    - {name: only_beta, ablation: only_beta}
  settings: null  # config.yaml's two settings would be merged in: one, the block's solver
  # issue 20: the levels over the whole 30 ms; Table 2's lightest point under one case (the
  # grids config.yaml has and this one does not run are null: --configfile merges the two)
  claim: [0.0, 0.03]
  under: {members: 2, setting: null, cases: [only_beta], grids: {m_out: [5], m_in: null, gravity: null}}
