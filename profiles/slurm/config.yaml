# Snakemake profile for a SLURM cluster (snakemake >= 9, snakemake-executor-plugin-slurm >= 2.0.1).
# Install:   .venv/bin/pip install -e ".[workflow,slurm]"
# Run:       .venv/bin/snakemake --profile profiles/slurm        (README: "On a SLURM cluster")
#
# What each SLURM job asks for (tests/test_slurm.py checks the plugin's sbatch calls against it):
#   * group job `sims`, up to 20 simulate_case jobs: --cpus-per-task=1 --mem 1000, -t 2 min per case
#     (-t 40 for 20 cases).
#   * group job `post`, the aggregation, figures and tables of up to 3 studies:
#     --cpus-per-task=1 --mem 1000, -t 5 min per job in it.
#   * write_report alone: --cpus-per-task=1 --mem 1000 -t 5.
# Why: the plugin runs the members of a group one after another (it starts the group's inner
# Snakemake with --jobs 1), so a group job uses one CPU at a time.  `cores: 1` makes Snakemake
# compute the group's resources for exactly that: with one core, every member is its own layer and
# layers run in series, so CPUs and memory are the largest member's and the runtime is the sum of
# the members'.  Without it Snakemake sums CPUs and memory over the group as if its 20 cases ran at
# once (20 CPUs, 20 GB): the job waits for ever on a smaller node, or holds 20 cores for work on one.
# (`--cores` is "local" in Snakemake's resource scopes: it bounds each group job, not how many jobs
# run at once; `jobs` does that.)
#
# What a site sets (here, or on the command line with --default-resources / --slurm-...):
#   slurm_partition  where the jobs go; unset, the plugin takes the cluster's default partition.
#   slurm_account    the account charged; unset, the plugin guesses it from `sacct` and goes on
#                    without one if it cannot (set `slurm-no-account: true` where none exist).
#   slurm-status-command  see the end of this file.
executor: slurm
jobs: 100                # SLURM jobs queued or running at once
cores: 1                 # CPUs one group job may use: its cases run in series on one CPU (see above)
latency-wait: 60         # seconds to wait for outputs to appear on a shared file system
retries: 0               # as locally: a failure stops the run, a rerun redoes what is missing
keep-incomplete: true    # keep the cases a failed or cancelled group job finished (see below)
rerun-incomplete: true   # a run killed half way redoes its unfinished jobs on the next run
default-resources:
  # slurm_partition: "standard"
  # slurm_account: "your_account"
  runtime: 5             # minutes per job (no full-config aggregation, figure or table takes 30 s)
  mem_mb: 1000           # one case holds under 400 MB (max_rss in results/benchmarks/)
  cpus_per_task: 1       # every rule is single-threaded
set-resources:
  simulate_case:
    runtime: 2           # minutes per case: the slowest full-config case takes 42 s
groups:                  # rule -> group: the jobs of a group go to SLURM together, as one job
  simulate_case: sims
  aggregate_study: post
  plot_fig4: post
  plot_fig6: post
  plot_fig7: post
  plot_fig8: post
  plot_fig9: post
  plot_fig10: post
  plot_fig11: post
  plot_fig12: post
  make_table: post
group-components:        # how many unconnected parts of the job graph one group job may take
  sims: 20               # 20 operating points per SLURM job
  post: 3                # the aggregation, figures and tables of 3 studies per SLURM job
# Job status: `squeue` works on every cluster, with or without an accounting database
# (slurmdbd), as long as SLURM keeps finished jobs listed for MinJobAge (default 300 s) seconds.
# `sacct` (the plugin's default whenever the binary is installed) sees no job at all where no
# accounting database runs: the workflow then waits for ever.  Sites with slurmdbd may set
# `sacct`, which also reports why a job failed.
slurm-status-command: squeue
#
# keep-incomplete: when a group job fails (a case faults, the job is cancelled or runs out of
# time), Snakemake would delete the outputs of *every* case in the group, also of those that had
# finished, and a rerun would redo all 20.  Every output of this workflow is written atomically
# (beside, then moved into place: bearstudy.io), so an output that exists is complete, and
# keeping them makes a rerun redo only the cases that are missing, as a local run does.
# retries: a retry resubmits the whole group (Snakemake forces every member); add `--retries 1`
# on clusters whose nodes fail or preempt often.
