from bearstudy.pipeline import aggregate_ensemble_under

aggregate_ensemble_under(snakemake.params.specs, list(snakemake.input), snakemake.output[0],  # noqa: F821
                         snakemake.params.window, snakemake.log[0], claim=snakemake.params.claim)  # noqa: F821
