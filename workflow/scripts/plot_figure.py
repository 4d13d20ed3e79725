import matplotlib

matplotlib.use("Agg")  # the workflow draws to files only; bearstudy.plots chooses no backend

from bearstudy.pipeline import plot_figure  # noqa: E402

stores = {k: snakemake.input[k] for k in ("ensemble", "ensemble_under") if k in snakemake.input.keys()}  # noqa: F821
plot_figure(snakemake.wildcards.fig, snakemake.input.data, snakemake.output[0],  # noqa: F821
            snakemake.log[0], stores=stores, **snakemake.params.options)  # noqa: F821
