from bearstudy.pipeline import aggregate_study

aggregate_study(snakemake.wildcards.study, snakemake.params.specs, list(snakemake.input),  # noqa: F821
                snakemake.output[0], snakemake.log[0])  # noqa: F821
