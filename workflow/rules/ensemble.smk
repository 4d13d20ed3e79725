# Issue 23: ensembles, many runs of one case in one process (bearstudy.ensemble).  One job is one
# case's ensemble (the rerun unit stays the case), its members integrated in threads on the cores
# snakemake gives the job; the aggregate holds, per window, the median and 10-90 % band over
# members of the pedestal signals' PTP and RMS (the ablation's windowed metrics).
import bearstudy.ensemble as be
from bearstudy.plans import ConfigError

try:
    ENSEMBLE_PLAN = be.plan_ensemble(config)  # None without the config's `ensemble` block
    # issue 20: Tables 2-3 and the gravity grid under every case (None without `ensemble.under`)
    UNDER_PLAN = be.plan_ensemble_under(config)
except ConfigError as err:
    raise ValueError(f"invalid config: {err}") from None
ENSEMBLE_STUDIES = ([] if ENSEMBLE_PLAN is None else [be.ENSEMBLE]) + (
    [] if UNDER_PLAN is None else [be.ENSEMBLE_UNDER])
ENSEMBLE_OUTPUTS = [f"{RESULTS}/{name}.zarr" for name in ENSEMBLE_STUDIES]


if ENSEMBLE_PLAN is not None:

    rule simulate_ensemble_case:
        """One case's ensemble: every member in one process, one store with a member dimension.
        threads: one per member; snakemake caps them at the cores it was given (-j)."""
        priority: 3
        output:
            directory(f"{RESULTS}/runs/{be.ENSEMBLE}/{{case}}.zarr"),
        params:
            spec=lambda wildcards: ENSEMBLE_PLAN.spec(wildcards.case),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/simulate/{be.ENSEMBLE}/{{case}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/simulate/{be.ENSEMBLE}/{{case}}.tsv"
        threads: ENSEMBLE_PLAN.members
        script:
            "../scripts/simulate_ensemble_case.py"

    rule aggregate_ensemble:
        """Per window: the members' PTP and RMS of the pedestal signals, their median and band."""
        input:
            [f"{RESULTS}/runs/{be.ENSEMBLE}/{name}.zarr" for name in ENSEMBLE_PLAN.cases],
        output:
            directory(f"{RESULTS}/{be.ENSEMBLE}.zarr"),
        params:
            specs=[ENSEMBLE_PLAN.spec(name) for name in ENSEMBLE_PLAN.cases],
            window=ENSEMBLE_PLAN.window,
            claim=list(ENSEMBLE_PLAN.claim),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/aggregate/{be.ENSEMBLE}.log",
        benchmark:
            f"{RESULTS}/benchmarks/aggregate/{be.ENSEMBLE}.tsv"
        script:
            "../scripts/aggregate_ensemble.py"


if UNDER_PLAN is not None:

    rule simulate_ensemble_under_case:
        """Issue 20: one grid point of Table 2, Table 3 or Sect 4.1 under one ensemble case, as an
        ensemble of ensemble.under.members (the rerun unit: the case x grid point)."""
        priority: 2
        output:
            directory(f"{RESULTS}/runs/{be.ENSEMBLE_UNDER}/{{case}}.zarr"),
        params:
            spec=lambda wildcards: UNDER_PLAN.spec(wildcards.case),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/simulate/{be.ENSEMBLE_UNDER}/{{case}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/simulate/{be.ENSEMBLE_UNDER}/{{case}}.tsv"
        threads: UNDER_PLAN.members
        script:
            "../scripts/simulate_ensemble_case.py"

    rule aggregate_ensemble_under:
        """Per window: the members' PTP and RMS of the pedestal and inner-ring signals, median and band."""
        input:
            [f"{RESULTS}/runs/{be.ENSEMBLE_UNDER}/{name}.zarr" for name in UNDER_PLAN.cases],
        output:
            directory(f"{RESULTS}/{be.ENSEMBLE_UNDER}.zarr"),
        params:
            specs=[UNDER_PLAN.spec(name) for name in UNDER_PLAN.cases],
            window=UNDER_PLAN.window,
            claim=list(UNDER_PLAN.claim),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/aggregate/{be.ENSEMBLE_UNDER}.log",
        benchmark:
            f"{RESULTS}/benchmarks/aggregate/{be.ENSEMBLE_UNDER}.tsv"
        script:
            "../scripts/aggregate_ensemble_under.py"
