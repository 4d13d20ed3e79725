# Issue 13: the paper's printed readings alone, in pairs and reverted (the `ablation` block of the
# config), the resolution check of the cases near the paper's PTP, and Tables 2-3 and the gravity
# grid under the reading the ablation selects (bearstudy.ablation).  The resolution and the
# under-reading runs depend on the ablation's results, so its aggregate is a checkpoint.


include: "ablation_common.smk"


if ABLATION is not None:

    rule simulate_ablation_case:
        """One ablation run (a divergence is recorded with its time).  The longest runs of the
        workflow, and the resolution and under-reading runs wait for all of them: they go first,
        so that the short grid cases fill the cores at the end instead of the long ones."""
        priority: 3
        output:
            directory(f"{RESULTS}/runs/{ba.ABLATION}/{{case}}.zarr"),
        params:
            spec=lambda wildcards: ABLATION.cases[wildcards.case].to_spec(),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/simulate/{ba.ABLATION}/{{case}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/simulate/{ba.ABLATION}/{{case}}.tsv"
        threads: 1
        script:
            "../scripts/simulate_ablation_case.py"

    rule simulate_resolution_case:
        """One resolution run.  Which runs there are depends on the ablation's results, so the
        ablation's aggregate (a checkpoint) is an input: a job that runs elsewhere (a SLURM node)
        reads the same plan from it."""
        priority: 2
        input:
            ablation=f"{RESULTS}/{ba.ABLATION}.zarr",
        output:
            directory(f"{RESULTS}/runs/{ba.RESOLUTION}/{{case}}.zarr"),
        params:
            spec=followup_spec(ba.RESOLUTION),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/simulate/{ba.RESOLUTION}/{{case}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/simulate/{ba.RESOLUTION}/{{case}}.tsv"
        threads: 1
        script:
            "../scripts/simulate_ablation_case.py"

    rule simulate_under_case:
        """One grid point of Table 2, Table 3 or Sect 4.1 under the reading selected from the
        ablation's results (bearstudy.ablation.select_for_studies): the checkpoint is an input."""
        priority: 2
        input:
            ablation=f"{RESULTS}/{ba.ABLATION}.zarr",
        output:
            directory(f"{RESULTS}/runs/{ba.UNDER}/{{case}}.zarr"),
        params:
            spec=followup_spec(ba.UNDER),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/simulate/{ba.UNDER}/{{case}}.log",
        benchmark:
            f"{RESULTS}/benchmarks/simulate/{ba.UNDER}/{{case}}.tsv"
        threads: 1
        script:
            "../scripts/simulate_ablation_case.py"

    checkpoint aggregate_ablation:
        """The ablation's windowed metrics (dims case, signal, window)."""
        priority: 3
        input:
            [case_store(ba.ABLATION, name) for name in ABLATION.cases],
        output:
            directory(f"{RESULTS}/{ba.ABLATION}.zarr"),
        params:
            name=ba.ABLATION,
            specs=[case.to_spec() for case in ABLATION.cases.values()],
            window=ba.window_length(config["ablation"]),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/aggregate/{ba.ABLATION}.log",
        benchmark:
            f"{RESULTS}/benchmarks/aggregate/{ba.ABLATION}.tsv"
        script:
            "../scripts/aggregate_ablation.py"

    rule aggregate_resolution:
        """The resolution runs' windowed metrics (dims case, signal, window)."""
        input:
            followup_stores(ba.RESOLUTION),
        output:
            directory(f"{RESULTS}/{ba.RESOLUTION}.zarr"),
        params:
            name=ba.RESOLUTION,
            specs=followup_specs(ba.RESOLUTION),
            window=ba.window_length(config["ablation"]),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/aggregate/{ba.RESOLUTION}.log",
        benchmark:
            f"{RESULTS}/benchmarks/aggregate/{ba.RESOLUTION}.tsv"
        script:
            "../scripts/aggregate_ablation.py"

    rule aggregate_under:
        """The windowed metrics of the studies under the selected reading (dims case, signal, window)."""
        input:
            followup_stores(ba.UNDER),
        output:
            directory(f"{RESULTS}/{ba.UNDER}.zarr"),
        params:
            name=ba.UNDER,
            specs=followup_specs(ba.UNDER),
            window=ba.window_length(config["ablation"]),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/aggregate/{ba.UNDER}.log",
        benchmark:
            f"{RESULTS}/benchmarks/aggregate/{ba.UNDER}.tsv"
        script:
            "../scripts/aggregate_ablation.py"

    rule plot_ablation:
        """Windowed PTP against time, one line per case, the paper's values as lines."""
        input:
            data=f"{RESULTS}/{ba.ABLATION}.zarr",
        output:
            report(f"{RESULTS}/figures/ablation_ptp.png", caption="../report/ablation.rst",
                   category="Figures"),
        conda:
            "../envs/bearstudy.yaml"
        log:
            f"{RESULTS}/logs/figures/ablation_ptp.log",
        benchmark:
            f"{RESULTS}/benchmarks/figures/ablation_ptp.tsv"
        script:
            "../scripts/plot_ablation.py"
