"""The workflow's figures and tables by name: the studies each is drawn from, the function that
draws it, and where it goes in the report (its paper section).

Pure data and the standard library (no matplotlib, numpy or Numba): the Snakefile reads it at
parse time.  A new figure is one line in :data:`FIGURES` (its function in any ``bearstudy``
module, called with one dataset per study) and one block in ``workflow/report/figures.rst``.

:func:`code_hash` fingerprints a figure's drawing code (its function and every module-level
helper, constant and ``from .x import name`` it reaches), so that the workflow re-renders
exactly the figures whose code changed.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

#: The report's sections, in the paper's order (the HTML report's categories, numbered).
SECTIONS = (
    "Sect 3: experimental verification",
    "Sect 4.1: extreme gravity",
    "Sect 4.2: load and rotational speed",
    "Sect 4.3: mass",
    "Beyond the paper: clearance and the load zone (issue 9)",
    "Beyond the paper: local defects and envelope analysis (issue 10)",
    "Beyond the paper: the cage as a body (issue 18)",
    "Beyond the paper: lubricated contacts and skidding (issue 19)",
)


class Product(NamedTuple):
    """A figure or table: ``function(*datasets, **kwargs, **options)`` with one dataset per study."""

    studies: tuple[str, ...]
    function: str  # "module:name" inside bearstudy
    section: str  # one of SECTIONS
    title: str  # "Fig 7: roller slip rate (Eq 30)"; a table's Markdown heading
    options: Mapping[str, str] = {}  # keyword -> config key (read from the workflow config)
    kwargs: Mapping[str, Any] = {}  # fixed keywords
    extra: Mapping[str, str] = {}  # keyword -> a study store passed where the config plans it

    @property
    def name(self) -> str:  # "Fig 7"
        return self.title.split(":")[0]

    @property
    def shows(self) -> str:  # "roller slip rate (Eq 30)"
        return self.title.partition(": ")[2]

    def inputs(self, config: Mapping[str, Any], store: Callable[[str], str]) -> dict[str, Any]:
        """The workflow inputs: ``data``, one store per study (``store(study)`` -> its path), and
        ``measured``, the measured signal's file where an option reads it and the config names one."""
        inputs: dict[str, Any] = {"data": [store(study) for study in self.studies]}
        if "measured" in self.options and config.get(self.options["measured"]):
            inputs["measured"] = config[self.options["measured"]]
        for key, study in self.extra.items():
            if planned(config, study):
                inputs[key] = store(study)
        return inputs

    def config_options(self, config: Mapping[str, Any]) -> dict[str, Any]:
        """The keywords read from the workflow config ({keyword: config[key]})."""
        return {key: config.get(name) for key, name in self.options.items()}

    def resolve(self) -> Callable:
        module, _, attr = self.function.partition(":")
        return getattr(importlib.import_module(f"bearstudy.{module}"), attr)


def planned(config: Mapping[str, Any], study: str) -> bool:
    """Whether a workflow config plans an optional store a figure can take: the ensembles
    (``ensemble:``) and the ensembles under every case (``ensemble.under``; issue 20)."""
    block = config.get("ensemble") or {}
    return bool(block) and (study == "ensemble" or (study == "ensemble_under" and bool(block.get("under"))))


_WINDOW = {"window": "fig_window"}
S3, S41, S42, S43, S_CLEARANCE, S_DEFECTS, S_CAGE, S_SKIDDING = SECTIONS

FIGURES: dict[str, Product] = {
    "fig4": Product(("validation",), "plots:fig4", S3, "Fig 4: pedestal acceleration, spectrum and PTP",
                    {**_WINDOW, "measured": "measured"},
                    extra={"ensemble": "ensemble", "ensemble_under": "ensemble_under"}),
    "fig6": Product(("gravity",), "plots:fig6", S41, "Fig 6: vibration acceleration against gravity"),
    "fig7": Product(("load_speed",), "plots:fig7", S42, "Fig 7: roller slip rate (Eq 30)"),
    "fig8": Product(("load_speed",), "plots:fig8", S42, "Fig 8: cage slip rate (Eq 32)"),
    "fig9": Product(("load_speed",), "plots:fig9", S42, "Fig 9: acceleration response (PTP)"),
    "fig10": Product(("load_speed",), "plots:fig10", S42, "Fig 10: roller displacement"),
    "fig11": Product(("mass_out",), "plots:fig11", S43, "Fig 11: outer raceway x acceleration against m_out",
                     _WINDOW),
    "fig12": Product(("mass_in",), "plots:fig12", S43, "Fig 12: inner raceway x acceleration against m_in",
                     _WINDOW),
    # the studies beyond the paper (bearstudy.plots_studies), drawn where the config plans them
    "clearance_load_zone": Product(("clearance",), "plots_studies:clearance_load_zone", S_CLEARANCE,
                                   "Load zone: roller load against the angle from the load line per "
                                   "clearance group, Harris' beside"),
    "clearance_slip": Product(("clearance",), "plots_studies:clearance_slip", S_CLEARANCE,
                              "Slip: cage and roller slip against load and speed per clearance group"),
    "clearance_vibration": Product(("clearance",), "plots_studies:clearance_vibration", S_CLEARANCE,
                                   "Vibration: pedestal PTP and RMS against clearance"),
    "defects_time": Product(("defects",), "plots_studies:defects_time", S_DEFECTS,
                            "Impacts: pedestal acceleration of each defect kind"),
    "defects_envelope": Product(("defects",), "plots_studies:defects_envelope", S_DEFECTS,
                                "Envelope spectra: each defect kind with its characteristic lines"),
    "defects_severity": Product(("defects",), "plots_studies:defects_severity", S_DEFECTS,
                                "Severity: kurtosis and envelope line amplitude against defect width"),
    "cage_orbit": Product(("cage",), "plots_studies:cage_orbit", S_CAGE,
                          "Cage orbits: the cage centre in its guiding clearance per guidance, speed and "
                          "load"),
    # issue 19: the lubricated bearing (bearstudy.plots_skidding)
    "skidding_map": Product(("skidding",), "plots_skidding:skidding_map", S_SKIDDING,
                            "Skidding map: cage slip against speed per load and oil temperature"),
    "skidding_load": Product(("skidding",), "plots_skidding:skidding_load", S_SKIDDING,
                             "Slip against load: cage, and rollers in and out of the load zone"),
    "skidding_film": Product(("skidding",), "plots_skidding:skidding_film", S_SKIDDING,
                             "Film against speed: minimum film and Lambda of the most loaded contact"),
}


def mass_table(ds: Any, study: str) -> Any:
    """Tables 2 and 3: ``comparisons.table_mass`` with the study's mass, signal and printed values."""
    from .comparisons import MASS_STUDIES, table_mass

    return table_mass(ds, *MASS_STUDIES[study])


TABLES: dict[str, Product] = {
    "table1": Product(("validation",), "comparisons:table1", S3, "Table 1: parameters as used"),
    "table2": Product(("mass_out",), "registry:mass_table", S43,
                      "Table 2: PTP and RMS of the outer raceway x acceleration [m s-2]",
                      kwargs={"study": "mass_out"}),
    "table3": Product(("mass_in",), "registry:mass_table", S43,
                      "Table 3: PTP and RMS of the inner raceway x acceleration [m s-2]",
                      kwargs={"study": "mass_in"}),
}


def category(name: str) -> str:
    """The HTML report's category of a figure or table: its numbered section ("3. Sect 4.2: ..."),
    so that the report's alphabetical menu follows the paper."""
    product = FIGURES.get(name) or TABLES[name]
    width = len(str(len(SECTIONS)))
    return f"{SECTIONS.index(product.section) + 1:0{width}d}. {product.section}"


def labels(name: str) -> dict[str, str]:
    """The HTML report's labels of a figure or table: its place in its section (tables first, the
    report sorts by the first label), its name and what it shows."""
    products = {**TABLES, **FIGURES}
    product = products[name]
    same = [k for k, p in products.items() if p.section == product.section]
    return {"#": str(same.index(name) + 1), "item": product.name, "shows": product.shows}


# ------------------------------------------------------------------------- code fingerprint
SOURCE = Path(__file__).parent  # where code_hash reads the modules (tests point it at a copy)


Imports = dict[str, tuple[str, str | None]]  # local name -> (module, name), or (module, None)


def _relative_imports(node: ast.ImportFrom) -> Imports:
    """``from .x import y as z`` -> {z: (x, y)}; ``from . import x as m`` -> {m: (x, None)}."""
    if node.level != 1:
        return {}
    return {a.asname or a.name: (node.module, a.name) if node.module else (a.name, None) for a in node.names}


@functools.cache
def _module_tree(module: str, root: Path) -> tuple[dict[str, list[tuple[str, ast.AST]]], Imports]:
    """A bearstudy module's top-level definitions by name (their text and node) and its relative
    imports (read, not imported: no matplotlib at parse time)."""
    source = (root / f"{module}.py").read_text()
    lines = source.splitlines(keepends=True)
    defs: dict[str, list[tuple[str, ast.AST]]] = {}
    imports: Imports = {}
    for node in ast.parse(source).body:  # the node's text, as ast.get_source_segment gives it
        first, last = node.lineno - 1, node.end_lineno - 1
        if last > first:
            text = "".join(lines[first:last]) + lines[last].encode()[:node.end_col_offset].decode()
        else:
            text = lines[first].encode()[node.col_offset:node.end_col_offset].decode()
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            defs.setdefault(node.name, []).append((text, node))
        elif isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for name in {n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)}:
                defs.setdefault(name, []).append((text, node))
        elif isinstance(node, ast.ImportFrom):
            imports.update(_relative_imports(node))
    return defs, imports


def code_hash(name: str) -> str:
    """SHA-256 (16 hex digits) of the code that draws figure or table ``name``: its function and,
    transitively, every module-level name it uses, followed across relative imports within
    bearstudy (``from .x import y``, ``from . import x`` then ``x.y``).  Comments inside those
    definitions count; the rest of each module does not."""
    product = FIGURES.get(name) or TABLES[name]
    todo: list[tuple[str, str]] = [tuple(product.function.split(":"))]
    seen: set[tuple[str, str]] = set()
    parts = []
    while todo:
        key = todo.pop()
        if key in seen:
            continue
        seen.add(key)
        module, attr = key
        defs, imports = _module_tree(module, SOURCE)
        if attr in imports and imports[attr][1] is not None:
            todo.append(imports[attr])
            continue
        for text, node in defs.get(attr, []):
            parts.append(f"{module}:{text}")
            local = dict(imports)
            for sub in ast.walk(node):
                if isinstance(sub, ast.ImportFrom):
                    local.update(_relative_imports(sub))
            for sub in ast.walk(node):
                if isinstance(sub, ast.Name) and (sub.id in defs or local.get(sub.id, ("", None))[1]):
                    todo.append(local[sub.id] if sub.id in local else (module, sub.id))
                elif (isinstance(sub, ast.Attribute) and isinstance(sub.value, ast.Name)
                      and sub.value.id in local and local[sub.value.id][1] is None):
                    todo.append((local[sub.value.id][0], sub.attr))
    return hashlib.sha256("\n".join(sorted(parts)).encode()).hexdigest()[:16]
