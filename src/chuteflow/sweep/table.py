"""Gathering a sweep: one row per case (sweep.csv), the dataset over the swept parameters (sweep.nc)."""

from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from rich.console import Console
from rich.table import Table

from .names import NOT_METRICS, RUN, SUMMARY, read_error
from .spec import Case, flatten


@dataclass
class SweepResult:
    """What a sweep produced: the table (one row per case), the dataset, figures, counts."""

    out: Path
    cases: list[Case]
    table: pd.DataFrame
    dataset: xr.Dataset
    figures: list[Path]
    ran: int
    skipped: int

    @property
    def failed(self) -> pd.DataFrame:
        return self.table[self.table["status"] == "failed"]


def _effective(c: Case, key: str) -> Any:
    if c.config is not None:
        section, name = key.split(".", 1)
        return c.config.model_dump(mode="json").get(section, {}).get(name)
    return c.overrides.get(key)


def case_row(c: Case, out: Path, parameters: Sequence[str]) -> dict[str, Any]:
    """One row of the table: key, label, status, error, the swept parameters, the flattened summary."""
    d = out / "cases" / c.key
    row: dict[str, Any] = {"case": c.key, "label": c.label}
    for p in parameters:
        row[p] = _effective(c, p)
    summary = None
    if (d / SUMMARY).is_file():
        with contextlib.suppress(OSError, ValueError):
            summary = json.loads((d / SUMMARY).read_text())
    if summary is not None:
        row["status"], row["error"] = "done", ""
        row.update(flatten({k: v for k, v in summary.items() if k not in NOT_METRICS}))
    else:
        err = read_error(d) if c.ok else c.error
        row["status"] = "failed" if err else "pending"
        row["error"] = err or ""
        row["regime"] = "failed" if err else "pending"
    with contextlib.suppress(OSError, ValueError):
        row["worker"] = json.loads((d / RUN).read_text()).get("worker", "")
    row["dir"] = str(Path("cases") / c.key)
    return row


def gather(cases: Sequence[Case], out: str | os.PathLike, parameters: Sequence[str]) -> pd.DataFrame:
    """The table of a sweep, one row per case, read from the case directories."""
    out = Path(out)
    rows = [case_row(c, out, parameters) for c in cases]
    df = pd.DataFrame(rows)
    for col in df.columns:
        df[col] = _tidy(df[col])
    return df


def _tidy(s: pd.Series) -> pd.Series:
    """A column netCDF can store: numbers as float/int/bool, anything else (or mixed) as strings."""
    vals = [v for v in s if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if all(isinstance(v, bool | np.bool_) for v in vals) and vals and len(vals) == len(s):
        return s.astype(bool)
    if all(isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool) for v in vals):
        return pd.to_numeric(s, errors="coerce")
    return s.map(lambda v: "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)).astype(object)


def to_dataset(table: pd.DataFrame, parameters: Sequence[str]) -> xr.Dataset:
    """The table as xarray: dimensions = the swept parameters when they form a full product, else a
    ``case`` dimension with the parameters as coordinates."""
    params = [p for p in parameters if p in table.columns]
    df = table.copy()
    regular = bool(params) and len(df) > 0 and not df.duplicated(params).any() and \
        math.prod(df[p].nunique() for p in params) == len(df) and not df[params].isna().any().any()
    if regular:
        ds = xr.Dataset.from_dataframe(df.set_index(params))
    else:
        df.index = pd.RangeIndex(len(df), name="case")
        ds = xr.Dataset.from_dataframe(df).set_coords(params)
    for name in list(ds.data_vars) + list(ds.coords):
        if ds[name].dtype == object:
            ds[name] = ds[name].fillna("").astype(str)
    return ds


def print_table(result: SweepResult, console: Console, limit: int = 60) -> None:
    """Cases with their regime and mean velocity (all when few, else the failed ones), then counts."""
    t = result.table
    params = [c for c in json.loads(result.dataset.attrs.get("parameters", "[]"))
              if c in t.columns and t[c].nunique(dropna=False) > 1]
    rows = t if len(t) <= limit else t[t["status"] != "done"]
    if len(rows):
        table = Table(title=f"sweep {result.dataset.attrs.get('name', '')}", header_style="bold")
        labels = bool((rows["label"] != "").any())
        cols = ["case", *(["label"] if labels else []), *params, "status", "regime", "v (m/s)", "error"]
        for col in cols:
            table.add_column(col, no_wrap=col != "error", overflow="ellipsis", max_width=60 if col == "error" else None)
        for _, r in rows.iterrows():
            v = r.get("mean_velocity")
            table.add_row(r["case"], *([str(r["label"])] if labels else []), *(_fmt(r[p]) for p in params),
                          r["status"], str(r.get("regime", "")), "" if v is None or pd.isna(v) else f"{v:.4g}",
                          str(r["error"]))
        console.print(table)
    n = t["status"].value_counts().to_dict()
    console.print(f"{len(t)} cases: {n.get('done', 0)} done ({result.skipped} already finished), "
                  f"{n.get('failed', 0)} failed, {n.get('pending', 0)} not finished -> "
                  f"{result.out / 'sweep.nc'}, {result.out / 'sweep.csv'}", highlight=False)


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)
