from bearstudy.ablation import UNDER_SIGNALS
from bearstudy.ensemble import ENSEMBLE_UNDER
from bearstudy.pipeline import aggregate_ensemble

aggregate_ensemble(snakemake.params.specs, list(snakemake.input), snakemake.output[0],  # noqa: F821
                   snakemake.params.window, snakemake.log[0], study_name=ENSEMBLE_UNDER,  # noqa: F821
                   signals=UNDER_SIGNALS, claim=snakemake.params.claim)  # noqa: F821
