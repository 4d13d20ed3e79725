from bearstudy.ablation import simulate_job

simulate_job(snakemake.params.spec, snakemake.output[0], snakemake.log[0])  # noqa: F821
