from bearstudy.pipeline import make_table

make_table(snakemake.wildcards.table, list(snakemake.input), snakemake.output.csv,  # noqa: F821
           snakemake.output.md, snakemake.log[0])  # noqa: F821
