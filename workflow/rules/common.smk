# Config validation and the study plan: every check runs here, before any job starts.
from snakemake.utils import validate

import bearstudy.plans as bs


validate(config, "../schemas/config.schema.yaml")

try:
    PLAN = bs.plan(config)
except bs.ConfigError as err:
    raise ValueError(f"invalid config: {err}") from None

RESULTS = "results"
FIGURES = ["fig4", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12"]
TABLES = ["table1", "table2", "table3"]
#: which study each figure and table is drawn from
FIGURE_STUDY = {"fig4": "validation", "fig6": "gravity", "fig7": "load_speed", "fig8": "load_speed",
                "fig9": "load_speed", "fig10": "load_speed", "fig11": "mass_out", "fig12": "mass_in"}
TABLE_STUDY = {"table1": "validation", "table2": "mass_out", "table3": "mass_in"}


wildcard_constraints:
    study="|".join(PLAN),
    case="[A-Za-z0-9_.]+",


def case_store(study, case):
    return f"{RESULTS}/runs/{study}/{case}.zarr"


def study_store(study):
    return f"{RESULTS}/{study}.zarr"


def case_spec(wildcards):
    return PLAN[wildcards.study].cases[wildcards.case].to_spec()


def study_case_stores(wildcards):
    return [case_store(wildcards.study, name) for name in PLAN[wildcards.study].cases]


def study_specs(wildcards):
    return [case.to_spec() for case in PLAN[wildcards.study].cases.values()]


def measured_input():
    return [config["measured"]] if config.get("measured") else []


def all_outputs():
    return (
        [f"{RESULTS}/figures/{fig}.png" for fig in FIGURES]
        + [f"{RESULTS}/tables/{t}.{ext}" for t in TABLES for ext in ("csv", "md")]
        + [f"{RESULTS}/report.md"]
        + ABLATION_OUTPUTS  # workflow/rules/ablation.smk
    )


FIGURE_OPTIONS = {
    "fig4": {"window": config["fig_window"], "measured": config.get("measured")},
    "fig11": {"window": config["fig_window"]},
    "fig12": {"window": config["fig_window"]},
}


def figure_png(fig):
    return report(f"{RESULTS}/figures/{fig}.png", caption=f"../report/{fig}.rst", category="Figures")
