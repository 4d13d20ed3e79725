# Snakemake profile for a SLURM cluster (snakemake >= 9, snakemake-executor-plugin-slurm >= 2.8).
# Install:   .venv/bin/pip install -e ".[workflow,slurm]"
# Run:       .venv/bin/snakemake --profile profiles/slurm        (README: "On a SLURM cluster")
#
# What each SLURM job asks for (tests/test_slurm.py checks the plugin's sbatch calls against it):
#   * the cases (simulate_case, simulate_ablation_case, simulate_resolution_case,
#     simulate_under_case) go as SLURM job arrays, one sbatch call for all the cases of a rule
#     that are ready, one array task per case; every task asks for one case: --cpus-per-task=1
#     --mem 1000 (+1 MB per MB of the encoded job list, the plugin's "memory fudge") -t 2 (30 for
#     an ablation, resolution or under-reading case).
#   * every other job (aggregation, figures, tables, report): --cpus-per-task=1 --mem 1000 -t 5.
#   * a resolution or under-reading case reads the ablation's aggregate (a checkpoint,
#     results/ablation.zarr) as its input, so its array goes once the ablation is aggregated.
# Why arrays, not Snakemake groups: a group job of N cases asks for N CPUs and N x the memory by
# default (Snakemake sums the resources of a group's jobs as if they ran at once), while the
# plugin runs a group's jobs one after another (its inner Snakemake runs with --jobs 1): 20 CPUs
# held, or pending for ever on a smaller node.  `cores: 1` makes Snakemake size a group for one
# CPU (every job its own layer, layers in series: the largest job's CPUs and memory, the sum of
# the runtimes), but this workflow has a checkpoint (aggregate_ablation), and with a checkpoint
# Snakemake 9 merges `group-components` chunks again on every DAG update (snakemake issue 1628):
# all 44 cases of the tiny config went into one group job, run in series on one CPU.  An array
# asks for exactly one case per task, its tasks run side by side, a failed or cancelled task
# costs only its own case, and a task starts one Snakemake instead of two (about 3 s less).
#
# What a site sets (here, or on the command line with --default-resources / --slurm-...):
#   slurm_partition  where the jobs go; unset, the plugin takes the cluster's default partition.
#   slurm_account    the account charged; unset, the plugin guesses it from `sacct` and goes on
#                    without one if it cannot (set `slurm-no-account: true` where none exist).
#   slurm-status-command  see below.
executor: slurm
jobs: 100                # SLURM jobs (array tasks included) queued or running at once
cores: 1                 # CPUs per job: every rule is single-threaded
latency-wait: 60         # seconds to wait for outputs to appear on a shared file system
retries: 0               # as locally: a failure stops the run, a rerun redoes what is missing
rerun-incomplete: true   # a run killed half way redoes its unfinished jobs on the next run
default-resources:
  # slurm_partition: "standard"
  # slurm_account: "your_account"
  runtime: 5             # minutes per job (no full-config aggregation, figure or table takes 30 s)
  mem_mb: 1000           # one case holds under 400 MB (max_rss in results/benchmarks/)
  cpus_per_task: 1       # every rule is single-threaded
set-resources:
  simulate_case:
    runtime: 2           # minutes per case: the slowest full-config grid case takes 42 s
  simulate_ablation_case:
    runtime: 30          # up to 303 s of wall per simulated second (docs/reproduction.md) x 2.5 s
  simulate_resolution_case:
    # minutes per case: a run lasts max(onset + margin, min_duration), at most the ablation's 2.5 s
    # (config.yaml, ablation.resolution).  RK4 at h/100^(1/4) = 0.063 us takes 3.2x the steps of
    # the ablation's h = 0.2 us (21-46 s of wall per simulated second): 66-145 s/s, so ~100-220 s
    # for the ~1.5 simulated s of the longest such run; DOP853 with steps <= 2 us, up to 303 s/s
    # for a runaway case (docs/reproduction.md): 2.5 s of it would take 13 min.  30 covers both.
    runtime: 30
  simulate_under_case:
    runtime: 30          # a grid point under the selected reading: an ablation case's solver and length
  simulate_ensemble_case:
    # one case's ensemble (config `ensemble`; off in config.yaml): its members in threads on the
    # job's CPUs, the same bits on any number; 1 CPU here as every job (the tiny config's two
    # members of 30 ms).  A site that runs issue 20's ensembles sets cpus_per_task: 8 here (and
    # mem_mb: members x one case's) and a runtime of its members / CPUs x one case's.
    runtime: 30
  simulate_ensemble_under_case:
    # one grid point's ensemble under a holding case (config `ensemble.under`, issue 20): as above
    runtime: 30
slurm-array-jobs: "simulate_case,simulate_ablation_case,simulate_resolution_case,simulate_under_case,simulate_ensemble_case,simulate_ensemble_under_case"
# Job status: `squeue` works on every cluster, with or without an accounting database
# (slurmdbd), as long as SLURM keeps finished jobs listed for MinJobAge (default 300 s) seconds.
# `sacct` (the plugin's default whenever the binary is installed) sees no job at all where no
# accounting database runs: the workflow then waits for ever.  Sites with slurmdbd may set
# `sacct`, which also reports why a job failed.
slurm-status-command: squeue
