$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  bearstudy workflow config: the studies of the paper's Sects 3-4 and how to simulate them.
  Structure is checked here; every value's range comes from bearstudy.FIELDS and
  bearstudy.SolverSettings (the same definition the API and the CLI use) and is checked by
  bearstudy.plans.plan before any job runs.
type: object
additionalProperties: false
required: [studies]
properties:
  variants:
    description: >
      Model variants to run every study with (bearstudy.VARIANTS): 'consistent' (the default
      model), 'paper' (the equations as printed, docs/model.md), ... A run of a variant other than
      'consistent' that diverges is recorded, not fatal. Default: bearstudy.plans.DEFAULT_VARIANTS.
    type: array
    items: {type: string}
    minItems: 1
    uniqueItems: true
  params:
    description: Parameter overrides for every case (names as in bearstudy.FIELDS; Table 1 otherwise).
    type: object
    default: {}
  solver:
    description: >
      Solver and sampling settings for every case: the fields of bearstudy.settings.SOLVER_FIELDS
      (their ranges and defaults are the package's, checked by bearstudy.plans.plan; this schema
      sets no solver default of its own).
    type: object
    default: {}
    properties:
      duration: {type: number, description: "simulated time [s]"}
      settle: {type: number, description: "time discarded before sampling [s], < duration"}
      sample_rate: {type: number, description: "output sample rate [Hz]; the paper's tests used 20 kHz"}
      method: {type: string, description: "integrator (bearstudy.integrators.METHODS)"}
      rtol: {type: number, description: relative tolerance}
      atol_scale: {type: number, description: factor on every absolute tolerance}
      atol: {type: object, description: "absolute tolerance per state group (bearstudy.settings.ATOL_GROUPS)"}
      h: {type: number, description: "RK4 step [s]"}
      max_step: {type: number, description: "largest adaptive step [s]"}
      max_steps: {type: integer, description: "step budget per run; past it a run fails (default model) or is recorded as diverged"}
      initial: {type: string, description: "initial state: equilibrium or zero"}
  studies:
    description: >
      The paper's studies (bearstudy.studies.STUDIES: validation, gravity, load_speed, mass_out,
      mass_in), each with a base point, a grid and optional solver overrides; the planner checks
      that every study is given and that its grid has the study's dimensions.  The studies beyond
      the paper (clearance, defects, cage: the engineering bearing) run only when given.
    type: object
    additionalProperties: {$ref: "#/$defs/study"}
  causes:
    description: >
      Changes to the validation case that might explain a gap between our magnitudes and the
      paper's; each is run and reported. A run that diverges is recorded, not fatal.
    type: array
    default: []
    items:
      type: object
      additionalProperties: false
      required: [name]
      properties:
        name: {type: string, pattern: "^[A-Za-z0-9_]+$", description: "a word naming the change"}
        description: {type: string, default: "", description: "what the change tests"}
        set: {type: object, default: {}, description: "parameter changes (bearstudy.FIELDS, or variant)"}
        solver: {type: object, default: {}, description: "solver changes (bearstudy.SolverSettings)"}
  ablation:
    description: >
      Issue 13: the validation case under each printed reading of the paper alone, in pairs and
      reverted (bearstudy.ablation; the switches of bearstudy.params.SWITCHES), PTP/RMS/kurtosis
      in time windows, and the resolution check of the cases near the paper's PTP. Every value
      is checked by bearstudy.plans_ablation.plan_ablation before any job runs. Absent or null: no
      ablation. The defaults of its keys are the package's (bearstudy.plans_ablation), not restated here.
    type: [object, "null"]
    default: null
    additionalProperties: false
    properties:
      description: {type: string, description: "why this ablation"}
      base: {type: object, description: "the operating point (bearstudy.FIELDS; no switch: the ablation sets them)"}
      solver: {type: object, description: "solver settings of every ablation run (bearstudy.SolverSettings)"}
      kinds: {type: array, items: {type: string}, minItems: 1, uniqueItems: true,
              description: "which cases: baseline, single, pair, reverted (bearstudy.plans_ablation.KINDS)"}
      window: {type: number, exclusiveMinimum: 0, description: "length of the metric windows [s]"}
      resolution:
        type: object
        additionalProperties: false
        description: the resolution check (bearstudy.plans_ablation.plan_resolution)
        properties:
          tighter: {type: array, items: {type: number}, description: "tolerance factors (SolverSettings.tighter)"}
          second: {type: object, description: "solver changes of the second method"}
          margin: {type: number, description: "run length past the onset [s]"}
          min_duration: {type: number, description: "shortest resolution run [s]"}
          closest: {type: integer, minimum: 1, description: "cases checked when none is within x2 of the paper"}
          max_steps: {type: integer, description: "step budget of the resolution runs"}
          cover_band: {type: boolean, description: "run past the first window within x2 of the paper too"}
          ode45: {type: object, description: "the ode45-like setting and its cases (cases: ablation case names)"}
      under:
        type: object
        additionalProperties: false
        description: >
          Tables 2-3 and the gravity grid under the case the ablation selects
          (bearstudy.plans_ablation.plan_under, bearstudy.ablation.select_for_studies)
        properties:
          grids:
            type: object
            additionalProperties: false
            description: "the values of each grid, each point one run (m_out, m_in, gravity; any of them)"
            properties:
              m_out: {type: array, items: {type: number}, minItems: 1, description: "Table 2's masses [kg]"}
              m_in: {type: array, items: {type: number}, minItems: 1, description: "Table 3's masses [kg]"}
              gravity: {type: array, items: {type: number}, minItems: 1, description: "Sect 4.1's gravities [g]"}
  ensemble:
    description: >
      Issue 23: ensembles, N runs of each listed case in one process, their start states
      perturbed on the roller revolution speeds (bearstudy.ensemble; member 0 unperturbed), one
      store per case with a member dimension, and results/ensemble.zarr with the windowed PTP and
      RMS and their median and 10-90 % band over members. Every value is checked by
      bearstudy.ensemble.plan_ensemble before any job runs (the perturbation against the basin
      bound, the memory guard against every member's samples). Absent or null: no ensembles.
    type: [object, "null"]
    default: null
    additionalProperties: false
    properties:
      description: {type: string, description: "why these ensembles"}
      members: {type: integer, minimum: 1, description: "members per case (one job's threads: one per member, capped at -j)"}
      perturb: {type: number, minimum: 0, description: "relative perturbation of the revolution speeds, below v_sat / (cage speed r_o)"}
      seed: {type: integer, minimum: 0, description: "seed of the perturbation (numpy SeedSequence(seed, spawn_key=(member,)))"}
      base: {type: object, description: "the operating point of every case (bearstudy.FIELDS), on top of params"}
      solver: {type: object, description: "solver settings of every case (bearstudy.SolverSettings), on top of solver"}
      window: {type: number, exclusiveMinimum: 0, description: "length of the metric windows [s] (default 0.1)"}
      settings:
        type: [object, "null"]
        description: "named solver settings (name -> changes); every case runs at each, named CASE__NAME (null: one, the block's solver)"
        additionalProperties: {type: object}
      claim:
        type: array
        description: "[start, end] [s]: the span the levels, the resolution verdict and the fit use (bearstudy.fit; default [1.2, 2.5])"
        items: {type: number, minimum: 0}
        minItems: 2
        maxItems: 2
      under:
        type: object
        description: "issue 20: Tables 2-3 and the gravity grid under every case, as ensembles (one job per case x grid point)"
        additionalProperties: false
        properties:
          members: {type: integer, minimum: 1, description: "members per grid point (default 4)"}
          setting: {type: [string, "null"], description: "the name of one of settings (default, or null: the first)"}
          cases: {type: array, items: {type: string}, minItems: 1, description: "names of cases to run under (default every case)"}
          grids:
            type: object
            description: "the grids run under every case: Table 2's m_out, Table 3's m_in, Sect 4.1's gravity"
            additionalProperties: false
            properties:
              m_out: {type: [array, "null"], items: {type: number}, minItems: 1, description: "Table 2's masses [kg] (null: not run)"}
              m_in: {type: [array, "null"], items: {type: number}, minItems: 1, description: "Table 3's masses [kg] (null: not run)"}
              gravity: {type: [array, "null"], items: {type: number}, minItems: 1, description: "Sect 4.1's gravities [g] (null: not run)"}
      cases:
        type: array
        description: "the cases, each an operating point of its own ensemble (one job, one store)"
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [name]
          properties:
            name: {type: string, pattern: "^[A-Za-z0-9]+(_[A-Za-z0-9]+)*$", description: "a word naming the case (its store)"}
            ablation: {type: string, description: "the switches of this ablation case (bearstudy.plans_ablation.ablation_cases: only_beta, pair_beta_inertia, ...)"}
            set: {type: object, description: "parameter changes (bearstudy.FIELDS, or variant)"}
            solver: {type: object, description: "solver changes of this case"}
            description: {type: string, description: "what the case is"}
  measured:
    description: >
      Optional measured signal to overlay on Fig 4: a CSV with columns time [s], ax, ay [m s-2].
      null: none (the paper's measured PTP values are marked on Fig 4 either way).
    type: [string, "null"]
    default: null
  fig_window:
    description: Length of the time window the time-series figures show [s].
    type: number
    exclusiveMinimum: 0
    default: 0.1
$defs:
  study:
    type: object
    additionalProperties: false
    default: {}
    properties:
      description: {type: string, default: "", description: "why this grid"}
      base: {type: object, default: {}, description: "parameter values for every case of the study"}
      grid: {type: object, default: {}, description: "parameter -> list of values (finite, unique; a name where the field has named values or choices: clearance CN, defect outer)",
             additionalProperties: {type: array, minItems: 1, uniqueItems: true, items: {type: [number, string]}}}
      solver: {type: object, default: {}, description: "solver overrides for the study"}
      variants: {type: ["array", "null"], default: null, items: {type: string},
                 description: "variants of this study (null: the study's own, bearstudy.studies.STUDIES, else the config's variants)"}
