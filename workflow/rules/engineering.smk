# The studies beyond the paper (issues 9 and 10): `clearance` and `defects` of config.yaml run
# through simulate_case and aggregate_study like the paper's; this file draws their figures
# (bearstudy.plots_studies), one rule with a {sfig} wildcard.  A study absent from the config
# draws nothing.

#: figure -> the study it is drawn from
STUDY_FIGURES = {
    "clearance_load_zone": "clearance",
    "clearance_slip": "clearance",
    "clearance_vibration": "clearance",
    "defects_time": "defects",
    "defects_envelope": "defects",
    "defects_severity": "defects",
}
STUDY_FIGURE_OUTPUTS = [f"{RESULTS}/figures/{fig}.png" for fig, study in STUDY_FIGURES.items() if study in PLAN]


rule plot_study_figure:
    """A figure of the clearance or defects study (bearstudy.plots_studies.<sfig>)."""
    input:
        data=lambda wildcards: study_store(STUDY_FIGURES[wildcards.sfig]),
    output:
        report(f"{RESULTS}/figures/{{sfig}}.png", caption="../report/engineering.rst",
               category="Beyond the paper", labels={"figure": "{sfig}"}),
    wildcard_constraints:
        sfig="|".join(STUDY_FIGURES),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/{{sfig}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/{{sfig}}.tsv"
    script:
        "../scripts/plot_study_figure.py"
