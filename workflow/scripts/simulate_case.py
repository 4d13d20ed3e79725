from bearstudy.pipeline import simulate_case

simulate_case(snakemake.params.spec, snakemake.output[0], snakemake.log[0])  # noqa: F821
