# bearstudy: reproduction of Li et al., Sects 3-4.  Checked against workflow/schemas/config.schema.yaml
# and, for every value's range, against bearstudy.FIELDS / SolverSettings before any job runs.

# 'consistent' is the default model, 'paper' the equations as printed (docs/model.md).  Every study
# runs with both; a paper-variant run that diverges is recorded in the report, not fatal.
variants: [consistent, paper]

# Table 1 holds unless overridden here (names as in bearstudy.FIELDS).
params: {}

# DOP853 at rtol 1e-7 is converged to 2 % in PTP and far better in RMS and slip
# (benchmarks/convergence.py, docs/model.md).  0.5 s with 0.1 s discarded: the equilibrium start
# needs no long settling, 0.4 s holds 20 shaft and 8 cage revolutions at 3000 r/min (7 shaft
# revolutions at the lowest speed), and it keeps the whole run within 10 minutes on 2 cores.
# 20 kHz is the paper's test sample rate.  The step budget turns a run-away paper-variant case
# into a recorded divergence instead of an hour of tiny steps.
solver:
  duration: 0.5
  settle: 0.1
  sample_rate: 20000
  method: dop853
  rtol: 1.0e-7
  max_steps: 2000000

studies:
  validation:
    description: Sect 3, Fig 4; 1 s for a 1.25 Hz spectrum resolution (the cage runs at 20 Hz).
    base: {speed: 3000, load: 20, gravity: 1}
    solver: {duration: 1.0, settle: 0.2}
  gravity:
    description: Sect 4.1, Fig 6; the paper's gravities, 1 g included as the reference.
    base: {speed: 3000, load: 20}
    grid: {gravity: [0.2, 0.6, 1, 3, 5]}
  load_speed:
    description: >
      Sect 4.2, Figs 7-10.  The paper prints no grid.  Loads from a quarter to five times the
      validation load, spaced roughly geometrically because the Hertz contact (exponent 10/9)
      and the slip respond to the load ratio; speeds from 1000 to 6000 r/min, half the N205's
      usual limiting speed, so that the centrifugal and slip trends show, 3000 r/min included.
    base: {gravity: 1}
    grid:
      load: [5, 10, 20, 50, 100]
      speed: [1000, 2000, 3000, 4500, 6000]
  mass_out:
    description: Sect 4.3, Table 2, Fig 11.
    base: {speed: 3000, load: 20, gravity: 1}
    grid: {m_out: [5, 10, 15]}
  mass_in:
    description: Sect 4.3, Table 3, Fig 12.
    base: {speed: 3000, load: 20, gravity: 1}
    grid: {m_in: [5, 10, 15]}
  # Beyond the paper (README, "Clearance and load zone"; bearstudy.engineering): the engineering
  # bearing (variant 'engineering': clearance, contact and pocket damping, ring weight, constant
  # load; docs/model.md) under each ISO 5753-1 clearance group, from a light load (the shaft's own
  # 71 N weight comes on top) to 1000 N, at three speeds.  60 runs of ~4.5 s each on one core.
  # From a zero start: when the study was built the equilibrium solve with clearance failed at 3 of
  # the 60 points (fixed since, equilibrium.py: all 60 converge); with damping a zero start settles
  # within 40 ms (docs/model.md) and the 0.1 s discarded cover it (where both starts ran: RMS
  # within 3 %, slips alike to 4 digits).  The README's findings were made from rest.
  clearance:
    description: >
      Issue 9: clearance groups x loads x speeds; the load zone against Harris' rigid-ring
      solution, and the slip against load and speed.  Loads spaced by ~x3 (the zone and the slip
      respond to load ratios); speeds a third of, equal to and twice the paper's 3000 r/min.
    solver: {initial: zero}
    grid:
      clearance: [C2, CN, C3, C4]
      load: [10, 30, 100, 300, 1000]
      speed: [1000, 3000, 6000]
  # Local defects (README, "Local defects"): 200 N and 3000 r/min give a load zone under the outer
  # defect (defect_angle -pi/2, the bottom).  The depth, 0.2 mm, exceeds every width's curvature
  # limit (2 mm on the inner race: 0.19 mm), so the roller reaches the curvature limit in every
  # defect and its size is set by the width alone.  0.6 s with 0.1 s discarded: the 0.5 s window
  # resolves 2 Hz, and BPFO (267 Hz) and 2 BSF (273 Hz) lie 5.5 Hz apart.  50 kHz keeps the
  # impacts' resonances (spectral kurtosis picks bands up to 25 kHz).  12 runs, 5-12 s each.
  defects:
    description: >
      Issue 10: no defect, outer, inner and roller defects (roller 1) in three widths; envelope
      lines against the kinematic and effective BPFO, BPFI and 2 BSF.  A labelled synthetic fault
      data set (README: one line loads it).
    base: {speed: 3000, load: 200, defect_depth: 2.0e-4}
    solver: {duration: 0.6, settle: 0.1, sample_rate: 50000}
    grid:
      defect: [none, outer, inner, roller]
      defect_width: [5.0e-4, 1.0e-3, 2.0e-3]
  # The cage as a body (docs/model.md, cage body; README, "The cage as a body"): the engineering
  # bearing with pockets of 0.2 mm play (a choice, not a catalogue value) and a land clearance of
  # 50 um (< half the play, so the land guides before the pockets), guided by its rollers or by a
  # land, at two speeds and loads.  0.1 s with 0.02 s discarded: the window holds at least one cage
  # revolution (20.6 Hz at 3000 r/min) for the whirl ratio.  12 runs, each about 2x the RHS calls
  # of the same run with the cage fixed (benchmarks/cage.py).
  cage:
    description: >
      Issue 18: the cage centre as a body, guided by its rollers, the outer land or the inner land,
      at two speeds and two loads: orbits in the guiding clearance, whirl ratio, land forces.
    base: {pocket_clearance: 2.0e-4, cage_clearance: 5.0e-5}
    solver: {duration: 0.1, settle: 0.02}
    grid:
      cage_guidance: [roller, outer_land, inner_land]
      speed: [3000, 6000]
      load: [30, 300]
  # Issue 19 (docs/model.md, lubricated contacts; bearstudy.skidding): the lubricated N205 (variant
  # 'lubricated': the engineering bearing with EHL film, traction, rolling forces and drag, ISO VG 68
  # mineral oil) from a light load (the shaft's 71 N weight on top) to 10 kN, from 1000 to 10 000
  # r/min, at 40, 70 and 100 degC: 36 runs.  0.2 s with 0.1 s discarded: the cage settles to its
  # slip within ~10 ms (drag / inertia), and the slip is converged to 1e-5 % points at the default
  # tolerance (benchmarks/lubricated.py).  Four loads a decade apart and three speeds: as few as make
  # each trend (Spearman rho over 3-4 points per line).
  skidding:
    description: >
      Issue 19: radial load x shaft speed x oil temperature, lubricated bearing; cage slip, roller
      slip in and out of the load zone, film and Lambda of the most loaded contact, against the
      published skidding trends (Harris 1966, Poplawski 1972, Guo & Keller 2020).
    solver: {duration: 0.2, settle: 0.1}
    grid:
      load: [10, 100, 1000, 10000]
      speed: [1000, 3000, 10000]
      oil_temperature: [40, 70, 100]

# The validation case under single changes, to test what could explain a gap between our
# magnitudes and the paper's (report section 6).  None of them is a fit to the paper.
causes:
  - name: reference
    description: the validation case as in the studies (0.5 s, 0.1 s discarded)
  - name: paper_variant
    description: the equations as printed
    set: {variant: paper}
  - name: zero_start
    description: start from rest with no settling (the start transient kept in the window)
    solver: {initial: zero, settle: 0.0}
  - name: paper_zero_start
    description: the equations as printed, from rest, no settling
    set: {variant: paper}
    solver: {initial: zero, settle: 0.0}
  - name: ring_gravity
    description: the weight of shaft and pedestal acts too (the paper puts gravity on the rollers only)
    set: {ring_gravity: true}
  - name: constant_load
    description: a constant load F_a instead of Eq 26's rotating sine
    set: {load_mode: constant}
  - name: sample_100kHz
    description: sampling at 100 kHz instead of 20 kHz (peaks between samples)
    solver: {sample_rate: 100000}
  - name: rk4_fixed_step
    description: the classical RK4 with a fixed 2 us step ("fourth-order derivation")
    solver: {method: rk4, h: 2.0e-6}
  - name: loose_dp54
    description: DP5(4) at rtol 1e-4 ("fifth-order control accuracy" with a loose tolerance)
    solver: {method: dp54, rtol: 1.0e-4}
  - name: ode45_defaults
    description: >
      DP5(4) with MATLAB ode45's default tolerances (rtol 1e-3, atol 1e-6 on every component,
      so on micrometre deflections too); 0.1 s only: past that its error grows and it needs
      ~16 M steps per second
    solver:
      method: dp54
      rtol: 1.0e-3
      atol: {spin_angle: 1.0e-6, angle: 1.0e-6, displacement: 1.0e-6, spin_speed: 1.0e-6,
             angular_speed: 1.0e-6, velocity: 1.0e-6}
      duration: 0.1
      settle: 0.05
      max_steps: 3000000

  - name: ode45_atol_100nm
    description: as ode45_defaults but atol 1e-7 on every component (100 nm on deflections)
    solver:
      method: dp54
      rtol: 1.0e-3
      atol: {spin_angle: 1.0e-7, angle: 1.0e-7, displacement: 1.0e-7, spin_speed: 1.0e-7,
             angular_speed: 1.0e-7, velocity: 1.0e-7}
      duration: 0.1
      settle: 0.05
  - name: ode45_atol_1nm
    description: as ode45_defaults but atol 1e-9 on every component (the loose rtol 1e-3 alone)
    solver:
      method: dp54
      rtol: 1.0e-3
      atol: {spin_angle: 1.0e-9, angle: 1.0e-9, displacement: 1.0e-9, spin_speed: 1.0e-9,
             angular_speed: 1.0e-9, velocity: 1.0e-9}
      duration: 0.1
      settle: 0.05

# Optional measured signal for Fig 4: CSV with columns time [s], ax, ay [m s-2].
measured: null

# Time window of the time-series figures (Figs 4, 11, 12) [s].
fig_window: 0.1

# Issue 13: the validation case under each printed reading alone, every pair of them, and the
# paper variant with each reverted (bearstudy.ablation; pocket_angle='absolute' cannot run,
# docs/model.md (b)).  2.5 s per case, PTP/RMS/kurtosis in 0.1 s windows.  RK4 at a fixed 0.2 us
# step: unlike the default DOP853 step (~5.9 us) it resolves the 124.6 kHz collective pocket mode
# and the 96-153 kHz contact modes (numerical damping 0.5/s at the pocket mode against its
# growth of 31/s with the cage speed, |R|^(1 ms) > 0.998 at the contact modes:
# tests/test_ablation.py).  Of the resolving settings it costs the least once a case runs away
# (46 s of wall per simulated second against 303 for DOP853 with steps <= 2 us, which is cheaper
# only while the case is calm: 7 against ~20 CPU s), and its cost does not depend on the case.
ablation:
  description: the validation case under the paper's printed readings, alone, in pairs, reverted
  base: {speed: 3000, load: 20, gravity: 1}
  solver: {duration: 2.5, settle: 0.0, sample_rate: 20000, method: rk4, h: 2.0e-7,
           max_steps: 13000000}
  window: 0.1
  # rerun the cases near the paper's PTP (or the closest ones) at 10x and 100x tighter tolerance
  # (RK4: h / 10^(1/4), h / 100^(1/4)) and with DOP853 at rtol 1e-7 and steps <= 2 us, from the
  # start to 0.5 s past the onset; and the ode45-like setting (DP5(4), rtol 1e-3, atol 1e-6 on
  # every group) with its own tighter tolerances.  cover_band: true would run each on past its
  # first window within the band (for a run-away that crosses it late: up to the whole 2.5 s).
  resolution:
    tighter: [10, 100]
    second: {method: dop853, rtol: 1.0e-7, max_step: 2.0e-6}
    max_steps: 40000000  # RK4 at h/100^(1/4) = 0.063 us: 16 M steps per simulated second
    margin: 0.5
    min_duration: 0.5
    cover_band: false
    closest: 2
    ode45:
      cases: [consistent, paper]
      method: dp54
      rtol: 1.0e-3
      atol: {spin_angle: 1.0e-6, angle: 1.0e-6, displacement: 1.0e-6, spin_speed: 1.0e-6,
             angular_speed: 1.0e-6, velocity: 1.0e-6}
      duration: 0.3
      max_step: 1.0e-4
      max_steps: 6000000
  # Table 2 (m_out), Table 3 (m_in) and Sect 4.1 (gravity) under the case the ablation selects
  # (bearstudy.ablation.select_for_studies: of the cases within x2 of the paper's PTP, the one with
  # the fewest printed readings; none within: the closest), at the ablation's settings, with the
  # levels taken from each run's own onset (report section 6.4).  The paper's grids.
  under:
    grids: {m_out: [5, 10, 15], m_in: [5, 10, 15], gravity: [0.2, 5]}

# Issues 23 and 20: ensembles, N runs of each case in one process (bearstudy.ensemble): start
# states that differ by a relative perturbation of the roller revolution speeds (member 0
# unperturbed), one store per case with a member dimension, and results/ensemble.zarr with each
# 0.1 s window's PTP and RMS, their median and 10-90 % band over members.  Issue 20 (docs/
# reproduction.md, "Issue 20: the level as an ensemble, and the reading chosen by fit"): the three
# holding cases of the ablation (Eq 5 as printed, alone or with Eq 1's or Eq 24's printed reading)
# over the whole 2.5 s at two settings that both resolve the 37.2 kHz pocket mode and the
# 124.6 kHz collective mode (numerical rate error <= 0.02 s-1); the levels, the resolution
# verdict and the reading chosen by fit over `claim`; Tables 2-3 and the gravity grid under every
# case (`under`), 4 members each at the rk4 setting.  Cost, measured (docs/reproduction.md, "Issue
# 20, measured"): 3885 s of wall for the 6 main jobs and 3022 s for the 21 under jobs on a 2-core
# machine, about 115 min in all; `ensemble: null` in your own config leaves them out.
ensemble:
  description: issue 20, the level of the Eq 5 regime as an ensemble, and the reading chosen by fit
  members: 8
  perturb: 1.0e-6
  seed: 0
  base: {speed: 3000, load: 20, gravity: 1}
  solver: {duration: 2.5, settle: 0.0, sample_rate: 20000, max_steps: 40000000}
  window: 0.1
  claim: [1.2, 2.5]
  settings:
    rk4: {method: rk4, h: 2.0e-7}
    rk4_half: {method: rk4, h: 1.0e-7}
  cases:
    - {name: only_beta, ablation: only_beta}
    - {name: pair_beta_inertia, ablation: pair_beta_inertia}
    - {name: pair_beta_outer, ablation: pair_beta_outer}
  under:
    members: 4
    setting: rk4
    grids: {m_out: [5, 10, 15], m_in: [5, 15], gravity: [0.2, 5]}
