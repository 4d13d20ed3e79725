# The ablation's plan and the resolution check's, which depends on the ablation's results
# (a checkpoint): the functions of workflow/rules/ablation.smk.
import bearstudy.ablation as ba

ABLATION = ba.plan_ablation(config)
#: the paper's other studies under the selected reading (the ablation's `under` block)
UNDER = ABLATION is not None and bool(config["ablation"].get("under"))
ABLATION_STUDIES = [] if ABLATION is None else [ba.ABLATION, ba.RESOLUTION] + ([ba.UNDER] if UNDER else [])
ABLATION_OUTPUTS = [] if ABLATION is None else [f"{RESULTS}/figures/ablation_ptp.png"]


def resolution_plan():
    from bearstudy.io import open_result

    store = checkpoints.aggregate_ablation.get().output[0]
    return ba.plan_resolution(config, open_result(store))


def resolution_spec(wildcards):
    return resolution_plan().cases[wildcards.case].to_spec()


def resolution_stores(wildcards):
    return [case_store(ba.RESOLUTION, name) for name in resolution_plan().cases]


def resolution_specs(wildcards):
    return [case.to_spec() for case in resolution_plan().cases.values()]




def under_plan():
    from bearstudy.io import open_result

    store = checkpoints.aggregate_ablation.get().output[0]
    return ba.plan_under(config, open_result(store))


def under_spec(wildcards):
    return under_plan().cases[wildcards.case].to_spec()


def under_stores(wildcards):
    return [case_store(ba.UNDER, name) for name in under_plan().cases]


def under_specs(wildcards):
    return [case.to_spec() for case in under_plan().cases.values()]
