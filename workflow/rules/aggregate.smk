rule aggregate_study:
    """A study's runs as one dataset with the grid as dimensions (ds.sel(speed=3000))."""
    input:
        study_case_stores,
    output:
        directory(f"{RESULTS}/{{study}}.zarr"),
    params:
        specs=study_specs,
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/aggregate/{{study}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/aggregate/{{study}}.tsv"
    script:
        "../scripts/aggregate_study.py"
