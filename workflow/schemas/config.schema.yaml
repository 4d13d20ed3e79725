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
      Model variants to run every study with: 'consistent' (the default model) and/or 'paper'
      (the equations as printed, docs/model.md). A paper-variant run that diverges is recorded,
      not fatal.
    type: array
    items: {enum: [consistent, paper]}
    minItems: 1
    uniqueItems: true
    default: [consistent, paper]
  params:
    description: Parameter overrides for every case (names as in bearstudy.FIELDS; Table 1 otherwise).
    type: object
    default: {}
  solver:
    description: Solver and sampling settings for every case (bearstudy.SolverSettings fields).
    type: object
    default: {}
    properties:
      duration: {type: number, default: 1.0, description: "simulated time [s]"}
      settle: {type: number, default: 0.2, description: "time discarded before sampling [s], < duration"}
      sample_rate: {type: number, default: 20000.0, description: "output sample rate [Hz]; the paper's tests used 20 kHz"}
      method: {enum: [rk4, dp54, dop853], default: dop853, description: integrator}
      rtol: {type: number, default: 1.0e-7, description: relative tolerance}
      atol_scale: {type: number, default: 1.0, description: factor on every absolute tolerance}
      atol: {type: object, default: {}, description: "absolute tolerance per state group (bearstudy.settings.ATOL_GROUPS)"}
      h: {type: number, default: 2.0e-7, description: "RK4 step [s]"}
      max_step: {type: number, default: 1.0e-4, description: "largest adaptive step [s]"}
      max_steps: {type: integer, default: 200000000, description: "step budget per run; past it a run fails (default model) or is recorded as diverged"}
      initial: {enum: [equilibrium, zero], default: equilibrium, description: "initial state"}
  studies:
    description: The paper's studies; each has a base point, a grid and optional solver overrides.
    type: object
    additionalProperties: false
    required: [validation, gravity, load_speed, mass_out, mass_in]
    properties:
      validation: {$ref: "#/$defs/study", description: "Sect 3, Fig 4: 3000 r/min, 20 N, 1 g"}
      gravity: {$ref: "#/$defs/study", description: "Sect 4.1, Fig 6: grid over gravity"}
      load_speed: {$ref: "#/$defs/study", description: "Sect 4.2, Figs 7-10: grid over load and speed"}
      mass_out: {$ref: "#/$defs/study", description: "Sect 4.3, Table 2, Fig 11: grid over m_out"}
      mass_in: {$ref: "#/$defs/study", description: "Sect 4.3, Table 3, Fig 12: grid over m_in"}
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
      grid: {type: object, default: {}, description: "parameter -> list of values (finite, unique)",
             additionalProperties: {type: array, minItems: 1, uniqueItems: true, items: {type: number}}}
      solver: {type: object, default: {}, description: "solver overrides for the study"}
