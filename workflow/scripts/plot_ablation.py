from bearstudy.ablation import plot_job

plot_job(snakemake.input.data, snakemake.output[0], snakemake.log[0])  # noqa: F821
