rule make_table:
    """Table 1 (parameters as used), Table 2 (m_out) and Table 3 (m_in), ours beside the paper's."""
    input:
        lambda wildcards: study_store(TABLE_STUDY[wildcards.table]),
    output:
        csv=report(f"{RESULTS}/tables/{{table}}.csv", caption="../report/tables.rst", category="Tables"),
        md=f"{RESULTS}/tables/{{table}}.md",
    wildcard_constraints:
        table="|".join(TABLES),
    conda:
        "../envs/bearstudy.yaml"
    log:
        f"{RESULTS}/logs/tables/{{table}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/tables/{{table}}.tsv"
    script:
        "../scripts/make_table.py"
