from bearstudy.pipeline import write_report

write_report({name: snakemake.input[name] for name in snakemake.params.studies},  # noqa: F821
             snakemake.output[0], snakemake.log[0], snakemake.params.measured)  # noqa: F821
