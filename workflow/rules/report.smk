REPORT_STUDIES = list(PLAN) + ABLATION_STUDIES + ENSEMBLE_STUDIES  # studies, causes, ablation.smk, ensemble.smk


rule write_report:
    """results/report.md: every number and trend of the paper beside ours, for each variant."""
    input:
        **{name: study_store(name) for name in REPORT_STUDIES},
        measured=measured_input(),
    output:
        report(f"{RESULTS}/report.md", caption="../report/report.rst", category="Report"),
    params:
        studies=REPORT_STUDIES,
        measured=config.get("measured"),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/report.log",
    benchmark:
        f"{RESULTS}/benchmarks/report.tsv"
    script:
        "../scripts/write_report.py"
