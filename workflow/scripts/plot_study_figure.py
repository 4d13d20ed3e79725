import matplotlib

matplotlib.use("Agg")

from bearstudy.plots_studies import draw  # noqa: E402

draw(snakemake.wildcards.sfig, snakemake.input.data, snakemake.output[0], snakemake.log[0])  # noqa: F821
