# One rule and one script per figure, so that editing a figure's script re-renders only that
# figure.  (A loop over the figures would be shorter, but a rule defined in a loop binds its
# script late: every rule would run the last figure's script.)


rule plot_fig4:
    input:
        data=study_store(FIGURE_STUDY["fig4"]),
        measured=measured_input(),
    output:
        figure_png("fig4"),
    params:
        options=FIGURE_OPTIONS.get("fig4", {}),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/fig4.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/fig4.tsv"
    script:
        "../scripts/plot_fig4.py"


rule plot_fig6:
    input:
        data=study_store(FIGURE_STUDY["fig6"]),
    output:
        figure_png("fig6"),
    params:
        options=FIGURE_OPTIONS.get("fig6", {}),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/fig6.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/fig6.tsv"
    script:
        "../scripts/plot_fig6.py"


rule plot_fig7:
    input:
        data=study_store(FIGURE_STUDY["fig7"]),
    output:
        figure_png("fig7"),
    params:
        options=FIGURE_OPTIONS.get("fig7", {}),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/fig7.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/fig7.tsv"
    script:
        "../scripts/plot_fig7.py"


rule plot_fig8:
    input:
        data=study_store(FIGURE_STUDY["fig8"]),
    output:
        figure_png("fig8"),
    params:
        options=FIGURE_OPTIONS.get("fig8", {}),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/fig8.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/fig8.tsv"
    script:
        "../scripts/plot_fig8.py"


rule plot_fig9:
    input:
        data=study_store(FIGURE_STUDY["fig9"]),
    output:
        figure_png("fig9"),
    params:
        options=FIGURE_OPTIONS.get("fig9", {}),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/fig9.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/fig9.tsv"
    script:
        "../scripts/plot_fig9.py"


rule plot_fig10:
    input:
        data=study_store(FIGURE_STUDY["fig10"]),
    output:
        figure_png("fig10"),
    params:
        options=FIGURE_OPTIONS.get("fig10", {}),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/fig10.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/fig10.tsv"
    script:
        "../scripts/plot_fig10.py"


rule plot_fig11:
    input:
        data=study_store(FIGURE_STUDY["fig11"]),
    output:
        figure_png("fig11"),
    params:
        options=FIGURE_OPTIONS.get("fig11", {}),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/fig11.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/fig11.tsv"
    script:
        "../scripts/plot_fig11.py"


rule plot_fig12:
    input:
        data=study_store(FIGURE_STUDY["fig12"]),
    output:
        figure_png("fig12"),
    params:
        options=FIGURE_OPTIONS.get("fig12", {}),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/figures/fig12.log",
    benchmark:
        f"{RESULTS}/benchmarks/figures/fig12.tsv"
    script:
        "../scripts/plot_fig12.py"
