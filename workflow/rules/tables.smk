# Every table of bearstudy.registry.TABLES by one rule, like figures.smk (params.code: the
# fingerprint of the code that builds the table).


rule make_table:
    """Table 1 (parameters as used), Table 2 (m_out) and Table 3 (m_in), ours beside the paper's."""
    input:
        lambda wildcards: TABLE_SPECS[wildcards.table].inputs(config, study_store)["data"],
    output:
        csv=report(
            f"{RESULTS}/tables/{{table}}.csv",
            caption="../report/tables.rst",
            category=lambda wildcards: registry.category(wildcards.table),
            labels=lambda wildcards: registry.labels(wildcards.table),
        ),
        md=f"{RESULTS}/tables/{{table}}.md",
    wildcard_constraints:
        table="|".join(TABLES),
    params:
        code=lambda wildcards: registry.code_hash(wildcards.table),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/tables/{{table}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/tables/{{table}}.tsv"
    script:
        "../scripts/make_table.py"
