# The ablation's plan and the resolution check's, which depends on the ablation's results
# (a checkpoint): the functions of workflow/rules/ablation.smk.
import bearstudy.ablation as ba

ABLATION = ba.plan_ablation(config)
ABLATION_STUDIES = [] if ABLATION is None else [ba.ABLATION, ba.RESOLUTION]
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


