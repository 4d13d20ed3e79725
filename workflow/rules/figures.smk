# Every figure of bearstudy.registry.FIGURES by one rule: {fig} picks the entry, whose studies
# give the inputs (Fig 4 also takes the measured signal) and the config its options.  The rule is
# not defined in a loop (a rule defined in a loop binds its script late).  params.code is the
# fingerprint of the figure's drawing code (registry.code_hash: its function and the helpers it
# reaches), so that editing one figure's code in plots.py re-renders that figure only; editing
# the script re-renders every figure.


rule plot_figure:
    """A figure of the paper (bearstudy.registry.FIGURES) -> results/figures/{fig}.png."""
    input:
        unpack(lambda wildcards: FIGURE_SPECS[wildcards.fig].inputs(config, study_store)),
    output:
        report(
            f"{RESULTS}/figures/{{fig}}.png",
            caption="../report/figures.rst",
            category=lambda wildcards: registry.category(wildcards.fig),
            labels=lambda wildcards: registry.labels(wildcards.fig),
        ),
    wildcard_constraints:
        fig="|".join(FIGURES),
    params:
        options=lambda wildcards: FIGURE_SPECS[wildcards.fig].config_options(config),
        code=lambda wildcards: registry.code_hash(wildcards.fig),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/{{fig}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/{{fig}}.tsv"
    script:
        "../scripts/plot_figure.py"
