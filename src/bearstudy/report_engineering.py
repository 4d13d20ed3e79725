"""The report's sections on the studies beyond the paper (``clearance``, ``defects``, ``cage``): Markdown
rendering only; every number, rule and verdict comes from :mod:`bearstudy.engineering`."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
import xarray as xr

from . import engineering as E
from .comparisons import HOLDS, fmt


def _md(df: pd.DataFrame) -> str:
    return df.to_markdown(index=False)


def _pct(x: float, digits: int = 3) -> str:
    return "n/a" if not np.isfinite(x) else f"{x * 100:+.{digits}g} %"


def _span(values, digits: int = 3, unit: str = "") -> str:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return "n/a"
    lo, hi = fmt(v.min(), digits), fmt(v.max(), digits)
    return (lo if lo == hi else f"{lo} to {hi}") + unit


def clearance_section(ds: xr.Dataset, number: int) -> list[str]:
    """The load zone against Harris, and the slip trends."""
    out = [f"## {number}. Beyond the paper: clearance and the load zone (issue 9)\n"]
    lz = E.load_zone_table(ds)
    speed = float(lz["speed [r/min]"].iloc[0]) if len(lz) else float("nan")
    out.append(
        f"The `engineering` bearing (docs/model.md: clearance, contact and pocket damping, the rings' "
        f"weight, a constant load) under the ISO 5753-1 clearance groups "
        f"{', '.join(E._groups(ds))}, loads {', '.join(f'{v:g}' for v in ds['load'].values)} N and speeds "
        f"{', '.join(f'{v:g}' for v in ds['speed'].values)} r/min. The radial load through the bearing is "
        "F_r = F_a + the shaft's weight. **Harris** (Harris & Kotzalas, *Rolling Bearing Analysis*, "
        "Sect 7.2; `bearstudy.theory`): rigid rings, Q(psi) = Q_max [1 - (1 - cos psi)/(2 eps)]^n, "
        "cos psi_l = P_d/(2 delta_r), n = 10/9, solved for the discrete 13 rollers at 64 positions of "
        "the roller set over one pitch and averaged on the same "
        f"{E.LOAD_ANGLE_STEP:g} degree bins as ours (the time mean of the inner race contact force of "
        "the rollers in each bin of the angle from the load line). Rule: a quantity **agrees** when "
        f"it is within {E.HARRIS_AGREE:.0%} of Harris': the ring displacement beyond the clearance "
        "delta_r - P_d/2 (it sets Harris' Q_max), the peak bin load, and the zone's spread (the "
        "load-weighted RMS angle about its centre). The zone's centre is the load-weighted mean "
        f"angle (psi > 0: the direction the rollers move). At {speed:g} r/min:\n")
    mine, theirs = lz["delta_r - P_d/2, ours [um]"], lz["delta_r - P_d/2, Harris [um]"]
    show = pd.DataFrame({
        "clearance": lz["clearance"], "load [N]": lz["load [N]"].map(lambda x: f"{x:g}"),
        "F_r [N]": lz["F_r [N]"].map(lambda x: fmt(x, 4)),
        "delta_r - P_d/2 [um] ours / Harris": [f"{fmt(a, 3)} / {fmt(b, 3)} ({_pct(d)})" for a, b, d in zip(
            mine, theirs, lz["delta dev"], strict=True)],
        "peak load [N] ours / Harris": [f"{fmt(a, 4)} / {fmt(b, 4)} ({_pct(d)})" for a, b, d in zip(
            lz["peak load, ours [N]"], lz["peak load, Harris [N]"], lz["peak dev"], strict=True)],
        "spread [deg] ours / Harris": [f"{fmt(a, 3)} / {fmt(b, 3)}" for a, b in zip(
            lz["spread, ours [deg]"], lz["spread, Harris [deg]"], strict=True)],
        "half-width [deg] ours / Harris": [f"{fmt(a, 3)} / {fmt(b, 3)}" for a, b in zip(
            lz["half-width, ours [deg]"], lz["half-width, Harris [deg]"], strict=True)],
        "centre [deg]": lz["centre, ours [deg]"].map(lambda x: fmt(x, 2)),
        "loaded share in Harris' zone": lz["loaded share in zone"].map(lambda x: fmt(x, 2)),
    })
    out.append(_md(show) + "\n")
    for key, what in (("delta", "delta_r - P_d/2"), ("peak", "the peak bin load"), ("spread", "the spread")):
        col = lz[f"{key} verdict"]
        devs = lz[f"{key} dev"].to_numpy(dtype=float)
        worst = float(devs[np.nanargmax(np.abs(devs))]) if np.isfinite(devs).any() else float("nan")
        out.append(f"- {what}: **agrees in {int((col == 'agrees').sum())} of {len(col)}** cases "
                   f"(largest deviation {_pct(worst)}).")
    centre = lz["centre, ours [deg]"]
    disp = lz["displacement angle, ours [deg]"]
    seated = lz["delta_r - P_d/2, ours [um]"].to_numpy(dtype=float)
    loose = lz[seated < 0]
    if len(loose):
        out.append("- " + ", ".join(f"{r['clearance']} at {r['load [N]']:g} N" for _, r in loose.iterrows())
                   + ": on average the rings do not close the clearance (delta_r < P_d/2): the shaft "
                   "rattles in it, its rollers loaded only part of the time.")
    out.append(f"- The simulated zone is centred at {_span(centre, 2, ' degree')} from the load line "
               f"(Harris: 0, no friction); the rings' mean relative displacement points "
               f"{_span(disp, 2, ' degree')} off it. The time-mean load of the rollers inside Harris' zone "
               f"is carried a share {_span(lz['loaded share in zone'], 2)} of the time: the rings and "
               "rollers vibrate, so contacts at the zone's edge open and close.")
    out.append("")
    out += _slip(ds)
    return out


def _slip(ds: xr.Dataset) -> list[str]:
    trends = E.slip_trends(ds)
    out = ["**Slip against load and speed.** Skidding studies of cylindrical roller bearings report "
           "slip that is high at light load and falls as the load rises, and rises with speed. Rule: "
           "\"decreases\"/\"increases\" holds when the mean Spearman rho over the lines of the other "
           "grid dimensions is at least 0.5 in that direction (as in section 3).\n"]
    show = pd.DataFrame({"slip": trends["metric"], "against": trends["along"],
                         "skidding studies": trends["direction"],
                         "ours": [f"**{v}** ({e})" for v, e in zip(trends["verdict"], trends["evidence"],
                                                                  strict=True)],
                         "range [%]": [f"{fmt(a, 3)} to {fmt(b, 3)}" for a, b in zip(
                             trends["min [%]"], trends["max [%]"], strict=True)]})
    out.append(_md(show) + "\n")
    lu = E.loaded_unloaded_slip(ds)
    Z = int(ds.attrs.get("param_Z", 13))
    out.append(f"- Rollers in bins loaded more than half the time slip {_span(lu['slip loaded [%]'])} %; "
               f"those loaded less than 1 % of the time {_span(lu['slip unloaded [%]'])} %. On average "
               f"{_span(lu['loaded share'] * Z, 2)} of the {Z} rollers are loaded over the grid "
               f"(clearance {_span(ds['clearance'].values * 1e6, 3, ' um')}, ring displacement beyond it "
               f"{_span(E.load_zone_table(ds)['delta_r - P_d/2, ours [um]'], 2, ' um')} at "
               "3000 r/min), so the mean roller slip (Eq 30, over all rollers) is mostly the unloaded "
               "rollers' slip.")
    verdict = trends.set_index(["metric", "along"])["verdict"]
    for metric in ("cage_slip_rate", "roller_slip_rate"):
        name = metric.split("_")[0]
        v = verdict.get((metric, "load"), "undetermined")
        if v == HOLDS:
            text = "**falls as the load rises**, as skidding studies report."
        elif v == "undetermined":
            text = "**undetermined** (too few loads or runs)."
        else:
            text = ("**does not fall clearly with load**, unlike skidding studies"
                    + (": the unloaded rollers set it, and their number changes little with load (above)."
                       if name == "roller" else "."))
        out.append(f"- {name} slip against load: ours {text}")
    if ds.sizes.get("speed", 0) >= 2:
        k = E.speed_exponent(ds)["exponent"]
        out.append(f"- Against speed the roller slip goes as n^k with k = {_span(k, 2)} (least squares in "
                   "log-log per clearance and load). In our model the only drag on an unloaded roller is "
                   "the cage pocket friction (Eq 7, Eq 10: Coulomb, independent of speed) and the raceway "
                   "traction depends on the sliding speed alone (Eq 15, saturating at v_sat): a roller "
                   "out of the zone loses spin at a rate that does not grow with speed for a time that "
                   "falls as 1/n, against a pure-rolling spin that grows as n, so its slip falls as "
                   "1/n^2. Skidding studies find slip rising with speed because the lubricant's drag on "
                   "rollers and cage grows with speed; our model has no lubricant drag.")
    out.append("")
    return out


def defects_section(ds: xr.Dataset, number: int) -> list[str]:
    """Detected envelope peaks against the kinematic and effective characteristic frequencies."""
    a = ds.attrs
    out = [f"## {number}. Beyond the paper: local defects and envelope analysis (issue 10)\n"]
    out.append(
        f"The `engineering` bearing at {fmt(a.get('param_speed', np.nan))} r/min and "
        f"{fmt(a.get('param_load', np.nan))} N, a defect of depth "
        f"{fmt(float(a.get('param_defect_depth', np.nan)) * 1e6, 3)} um (every width curvature-limited: "
        f"docs/model.md) on the outer race, the inner race or roller {a.get('param_defect_roller', 1)}. "
        f"Envelope analysis of `{E.ENVELOPE_SIGNAL}` (`bearstudy.envelope`: band by spectral kurtosis, "
        "Butterworth band-pass, Hilbert envelope, Hann-windowed spectrum); the detected peak is the "
        "largest envelope amplitude within max(1 bin, 1 %) of the effective line (the run's own mean "
        "cage and spin speeds: the slip is in it), the kinematic line from the geometry (Harris). "
        f"Rule: a defect's line **stands out** when its amplitude is at least {E.CONTRAST:g} x the "
        "healthy bearing's at the same frequency, read in the same band (the contrast; a healthy "
        "bearing with clearance has a BPFO line of its own). The prominence is the line over the "
        "median envelope spectrum from 0.5 f to 1.5 f.\n")
    df = E.defect_frequencies(ds)
    if df.empty:
        return out + ["No defect case in this study.\n"]
    res = float(df["resolution [Hz]"].iloc[0])
    show = pd.DataFrame({
        "defect": df["defect"], "width [mm]": df["width [mm]"].map(lambda x: f"{x:g}"), "line": df["line"],
        "kinematic [Hz]": df["kinematic [Hz]"].map(lambda x: fmt(x, 5)),
        "effective [Hz]": df["effective [Hz]"].map(lambda x: fmt(x, 5)),
        "detected [Hz]": df["detected [Hz]"].map(lambda x: fmt(x, 5)),
        "vs kinematic": df["vs kinematic [%]"].map(lambda x: "n/a" if not np.isfinite(x) else f"{x:+.3f} %"),
        "vs effective": df["vs effective [%]"].map(lambda x: "n/a" if not np.isfinite(x) else f"{x:+.3f} %"),
        "amplitude [m s-2]": df["amplitude"].map(lambda x: fmt(x, 3)),
        "healthy, same band [m s-2]": df["healthy amplitude"].map(lambda x: fmt(x, 3)),
        "contrast": df["contrast"].map(lambda x: fmt(x, 3)),
        "prominence": df["prominence"].map(lambda x: fmt(x, 3)),
        "kurtosis": df["kurtosis"].map(lambda x: fmt(x, 3)),
        "verdict": df["verdict"]})
    out.append(_md(show) + "\n")
    eff = df["vs effective [%]"].to_numpy(dtype=float)
    kin = df["kinematic [Hz]"].to_numpy(dtype=float)
    kin_eff = (df["effective [Hz]"].to_numpy(dtype=float) - kin) / kin * 100
    out.append(f"- Frequency resolution 1/T = {fmt(res, 3)} Hz; the detected peaks lie "
               f"{_span(np.abs(eff), 3, ' %')} from the effective lines and "
               f"{_span(np.abs(df['vs kinematic [%]']), 3, ' %')} from the kinematic ones. The effective "
               f"lines differ from the kinematic ones by {_span(kin_eff, 3, ' %')} (the slip).")
    n_out = int((df["verdict"] == "stands out").sum())
    healthy_k = (float(ds["kurtosis"].sel(defect="none", signal=E.ENVELOPE_SIGNAL).mean())
                 if "none" in ds["defect"].values else float("nan"))
    out.append(f"- {n_out} of {len(df)} defect lines stand out. Kurtosis of {E.ENVELOPE_SIGNAL}: "
               + ", ".join(f"{k} {_span(g['kurtosis'], 3)}" for k, g in df.groupby("defect", sort=False))
               + (f"; no defect {fmt(healthy_k, 3)}" if np.isfinite(healthy_k) else "") + ".")
    out.append("")
    return out


def cage_table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per case of the cage study: the orbit's mean eccentricity over its guiding
    clearance, the whirl ratio, the land force and the cage slip (Eq 32)."""
    rows = []
    for variant in ds["variant"].values:
        for guide in ds["cage_guidance"].values:
            for speed in ds["speed"].values:
                for load in ds["load"].values:
                    run = ds.sel(variant=variant, cage_guidance=guide, speed=speed, load=load)
                    rows.append({"guidance": str(guide), "speed [r/min]": float(speed),
                                 "load [N]": float(load),
                                 "clearance [um]": float(run["cage_guiding_clearance"]) * 1e6,
                                 "mean eccentricity / clearance": float(run["cage_mean_eccentricity"]),
                                 "whirl ratio": float(run["cage_whirl_ratio"]),
                                 "land force mean [N]": float(run["cage_land_force_mean"]),
                                 "land force max [N]": float(run["cage_land_force_max"]),
                                 "cage slip [%]": float(run["cage_slip_rate"])})
    return pd.DataFrame(rows)


def cage_section(ds: xr.Dataset, number: int) -> list[str]:
    """The cage as a body (issue 18): orbits, whirl and land forces per guidance, speed and load."""
    df = cage_table(ds)
    out = [f"## {number}. Beyond the paper: the cage as a body (issue 18)\n",
           "The `engineering` bearing with the cage centre as a body (docs/model.md, cage body: mass, "
           "weight, the pocket forces of Eqs 8-11 at the pockets' real positions, a land contact with "
           f"friction), pocket play {_span(ds.attrs.get('param_pocket_clearance', np.nan) * 1e6, 3, ' um')}, "
           "guided by its rollers or by a land. Figure `cage_orbit` draws each orbit in its clearance "
           "as Ghaisas, Wassgren & Sadeghi (2004) draw theirs.\n", _md(df.round(4)), ""]
    land = df[df["guidance"] != "roller"]
    if not land.empty:
        out.append(f"- On a land the cage runs at {_span(land['mean eccentricity / clearance'], 3)} of its "
                   f"clearance on average (1: on the land), with land forces up to "
                   f"{_span(land['land force max [N]'], 3, ' N')}, against its weight of "
                   f"{fmt(float(ds.attrs.get('param_gravity', 1.0)) * 9.8 * _cage_mass(ds), 3)} N.")
    out.append(f"- Whirl ratio (whirl speed over cage speed): {_span(df['whirl ratio'], 3)}; cage slip "
               f"{_span(df['cage slip [%]'], 3, ' %')}.")
    out.append("")
    return out


def _cage_mass(ds: xr.Dataset) -> float:
    a = ds.attrs
    mass = float(a.get("param_cage_mass", 0.0))
    return mass if mass > 0 else float(a["param_I_c"]) / float(a["param_r_m"]) ** 2


def skidding_section(ds: xr.Dataset, number: int) -> list[str]:
    """Issue 19: the skidding trends of the lubricated bearing beside the published ones."""
    from . import skidding as S

    out = [f"## {number}. Beyond the paper: lubricated contacts and skidding (issue 19)\n"]
    v = S._variant(ds)
    out.append(
        f"The `{v}` bearing (docs/model.md, lubricated contacts: the engineering bearing with EHL "
        "film, traction, rolling forces and drag; ISO VG 68 mineral oil) at radial loads "
        f"{', '.join(f'{x:g}' for x in ds['load'].values)} N (the shaft's weight comes on top), speeds "
        f"{', '.join(f'{x:g}' for x in ds['speed'].values)} r/min and oil temperatures "
        f"{', '.join(f'{x:g}' for x in ds['oil_temperature'].values)} degC. Rule: along each "
        "dimension, Spearman's rho of the slip over every line of the other two; a published trend "
        f"**holds** when the mean rho has its sign and |mean rho| >= {S.TREND_RHO:g}.\n")
    summary = S.summary(ds)
    out.append(_md(summary) + "\n")
    h = S.headline(ds)
    out.append(f"- Cage slip against speed at the lightest load ({h['lightest_load']:g} N, "
               f"{h['oil_temperature']:g} degC): rho = {fmt(h['rho_speed'], 2)}; against load at the "
               f"highest speed ({h['highest_speed']:g} r/min): rho = {fmt(h['rho_load'], 2)}.")
    cage = ds["cage_slip_rate"].sel(variant=v)
    out.append(f"- Cage slip spans {_span(cage.values, 3, ' %')}; roller slip in the load zone "
               f"{_span(ds['roller_slip_in_zone'].sel(variant=v).values, 3, ' %')}, outside it "
               f"{_span(ds['roller_slip_out_zone'].sel(variant=v).values, 3, ' %')}. Minimum film on the "
               f"most loaded contact {_span(ds['film_min_loaded'].sel(variant=v).values * 1e6, 3, ' um')}, "
               f"Lambda {_span(ds['lambda_loaded'].sel(variant=v).values, 3)}; traction power "
               f"{_span(ds['traction_power'].sel(variant=v).values, 3, ' W')}, rolling forces and drag "
               f"{_span(ds['drag_power'].sel(variant=v).values, 3, ' W')}.")
    bad = S.invalid_cases(ds)
    if bad:
        loads = sorted({c["load"] for c in bad})
        out.append(f"- {len(bad)} of {int(ds['run_valid'].size)} runs fail a bound of the validity "
                   f"envelope (docs/model.md; at {', '.join(f'{x:g}' for x in loads)} N): their numbers "
                   "are in the table and the rules, but they are not the bearing's.")
    held = summary[summary["slip"] == "cage_slip_rate"].set_index("against")["verdict"].to_dict()
    verdicts = summary.set_index(["slip", "against"])["verdict"].to_dict()
    out.append(
        "- Published: Harris 1966 and Poplawski 1972 (cylindrical roller bearings, traction against "
        "viscous drag of rollers and cage) and Guo & Keller 2020 (a wind-turbine gearbox bearing: 60 % "
        "cage and 80 % unloaded-roller slip at low load and cold oil) find the slip rising with speed, "
        "falling with load and falling as the oil warms. Ours, cage slip: speed "
        f"{held.get('speed', 'n/a')}, load {held.get('load', 'n/a')}, oil temperature "
        f"{held.get('oil_temperature', 'n/a')}; roller slip outside the load zone: speed "
        f"{verdicts.get(('roller_slip_out_zone', 'speed'), 'n/a')}, load "
        f"{verdicts.get(('roller_slip_out_zone', 'load'), 'n/a')}, oil temperature "
        f"{verdicts.get(('roller_slip_out_zone', 'oil_temperature'), 'n/a')}.")
    by_load = S.line_rhos(ds, "cage_slip_rate", "oil_temperature", "load")
    if by_load:
        falls = [f"{k:g}" for k, r in by_load.items() if r <= -S.TREND_RHO]
        rises = [f"{k:g}" for k, r in by_load.items() if r >= S.TREND_RHO]
        out.append(
            "- Cage slip against oil temperature, mean rho over the speeds at each load: "
            + ", ".join(f"{k:g} N {fmt(r, 2)}" for k, r in by_load.items())
            + f". It falls as the oil warms (as published) at {', '.join(falls) or 'no'} N and rises at "
            f"{', '.join(rises) or 'no'} N.")
    out.append(
        "- Why (docs/model.md, lubricated contacts, what the skidding runs found): the cage is braked "
        "by the rolling forces and the mixture's drag, both rising with speed, and driven by the "
        "loaded rollers' traction, which grows with load; so its slip rises with speed and falls with "
        "load. Where the load is light the traction's zero-slip slope (eta_p / (h p), eta0^0.31 exp("
        "alpha p)) falls as the oil thins faster than the brake (the rolling forces fall as eta0^0.66, "
        "the drag is inertial, rho_mix v^2): a warm oil brakes less but drives less still, and the "
        "slip rises as the oil warms; the viscous losses that make a cold oil brake more in a real "
        "bearing (churning, the roller-pocket and roller-end hydrodynamic drag) are not in the "
        "model. Nothing brakes a roller's spin but the pocket's Coulomb friction (the rolling forces "
        "and the drag act on its orbit), while the centrifugal contact that restores the spin grows "
        "as n^2: the unloaded rollers' slip falls with speed, unlike the published one. With "
        "Parker's oil-air fraction (a jet-lubricated cavity) every slip stays below a percent, far "
        "below Guo & Keller's; an oil bath (`oil_fraction = 0.3`) gives several percent.")
    if float(ds["load"].max()) < 1000.0:  # the safeguard's share was measured at 10 and 1000 N
        out[-1] += "\n"
        return out
    out.append(
        "- Which numbers are the physics': where the loaded contacts are heavy (1000 N and above in "
        "this grid) the cage slip is set by the traction's numerical compliance (`traction_relaxation`"
        f" = {fmt(float(ds.attrs.get('param_traction_relaxation', 2e-5)) * 1e6, 3)} us; docs/"
        "reproduction.md, what the skidding study found: proportional to it down to 0.2 us): there "
        "it is an upper bound, and its temperature trend no evidence either way; at 10 N the default "
        "underestimates the cage slip by about 20 %.\n")
    return out


def sections(studies: Mapping[str, xr.Dataset], first: int) -> list[str]:
    """The sections of the studies beyond the paper that ``studies`` holds, numbered from ``first``."""
    out: list[str] = []
    number = first
    for name, section in ((E.CLEARANCE, clearance_section), (E.DEFECTS, defects_section),
                          (E.CAGE, cage_section), (E.SKIDDING, skidding_section)):
        if name in studies:
            out += section(studies[name], number)
            number += 1
    return out
