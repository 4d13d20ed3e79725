rule simulate_case:
    """One operating point of one study (a paper-variant run that diverges is stored as such)."""
    output:
        directory(f"{RESULTS}/runs/{{study}}/{{case}}.zarr"),
    params:
        spec=case_spec,
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/simulate/{{study}}/{{case}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/simulate/{{study}}/{{case}}.tsv"
    threads: 1
    script:
        "../scripts/simulate_case.py"
