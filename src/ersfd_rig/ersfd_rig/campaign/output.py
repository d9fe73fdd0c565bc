"""A study's files: ``DIR/<study>/<study>.json``, one CSV per curve in ``DIR/<study>/curves/``.

The JSON holds the study (claim, choices, variants asked for), the options, every variant's
parameters, peaks (journal = damper station and disk; um 0-pk and pk-pk; Omega_1), jumps and
run-up/HB peak ratio, the fig. 4 zeta1 searches and the failures. Curves are CSV with a header
row: ``<nn>_<slug>_hb.csv`` (every harmonic-balance root: columns of
:data:`ersfd_rig.campaign.variant.HB_COLUMNS`) and ``<nn>_<slug>_runup.csv`` (per revolution:
:data:`ersfd_rig.campaign.variant.RUNUP_COLUMNS`).
"""
from __future__ import annotations

import csv
import json
import re
from pathlib import Path

from ersfd_rig.campaign.variant import HB_COLUMNS, RUNUP_COLUMNS

ROW_KEYS = ("hb_rows", "runup_rows")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_")[:48] or "variant"


def _write_csv(path: Path, columns, rows) -> None:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in rows:
            w.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row])


def study_dir(output_dir, name: str) -> Path:
    return Path(output_dir) / name


def write_study(output_dir, study, options, campaign) -> tuple[Path, dict]:
    """Write the CSVs and the JSON of a finished campaign; returns (json path, document)."""
    out = study_dir(output_dir, study.name)
    curves = out / "curves"
    curves.mkdir(parents=True, exist_ok=True)
    variants = []
    for n, result in enumerate(campaign.variants):
        entry = {k: v for k, v in result.items() if k not in ROW_KEYS}
        files = {}
        stem = f"{n:02d}_{_slug(result['label'])}"
        if result.get("hb_rows") is not None:
            files["hb"] = f"curves/{stem}_hb.csv"
            _write_csv(out / files["hb"], HB_COLUMNS, result["hb_rows"])
        if result.get("runup_rows") is not None:
            files["runup"] = f"curves/{stem}_runup.csv"
            _write_csv(out / files["runup"], RUNUP_COLUMNS, result["runup_rows"])
        entry["csv"] = files
        variants.append(entry)
    doc = dict(study=study.to_dict(), options=options.to_dict(), variants=variants, searches=campaign.searches,
               failed=[dict(label=r.get("label", r.get("mapping")), overrides=r.get("overrides"), reason=r.get("reason"))
                       for r in campaign.failed],
               computed=campaign.computed, cached=campaign.cached, seconds=campaign.seconds, workers=campaign.workers)
    path = out / f"{study.name}.json"
    path.write_text(json.dumps(doc, indent=1, allow_nan=False, default=float) + "\n")
    return path, doc


def read_study(path) -> dict:
    """A study JSON written by :func:`write_study`."""
    return json.loads(Path(path).read_text())


def read_csv(path) -> dict:
    """A curve CSV as column name -> list of floats."""
    with Path(path).open(newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {h: [float(r[i]) for r in body] for i, h in enumerate(header)}
