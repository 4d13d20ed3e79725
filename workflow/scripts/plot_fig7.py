from bearstudy.pipeline import plot_figure

plot_figure("fig7", [snakemake.input.data], snakemake.output[0], snakemake.log[0],  # noqa: F821
            **snakemake.params.options)  # noqa: F821
