# Snakemake profile for a SLURM cluster (snakemake >= 8 executor plugins).
# Install:   .venv/bin/pip install -e ".[workflow,slurm]"
# Run:       .venv/bin/snakemake --profile profiles/slurm
# Each simulate_case job is one single-threaded process of a few seconds to a minute; grouping
# them keeps the scheduler's per-job overhead small.  Adjust partition/account to your site.
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
rerun-incomplete: true
default-resources:
  slurm_partition: "standard"
  slurm_account: "your_account"
  runtime: 30          # minutes
  mem_mb: 2000
  cpus_per_task: 1
groups:
  simulate_case: sims
group-components:
  sims: 20             # 20 operating points per SLURM job
