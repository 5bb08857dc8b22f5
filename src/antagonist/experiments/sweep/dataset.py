"""The results of a sweep: the xarray Dataset assembled from its tasks, and the files written from it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from antagonist._version import __version__
from antagonist.analysis.arm_metrics import metric_registry
from antagonist.experiments.sweep.spec import SweepSpec
from antagonist.outputs import atomic_path, write_text
from antagonist.viz.plotting import save_figure
from antagonist.viz.sweep_figures import SWEEP_FIGURES, plot_sweep

__all__ = ["assemble", "write_outputs"]


def assemble(spec: SweepSpec, results: list[dict]):
    """The xarray Dataset of a sweep from its task results (in task order)."""
    import xarray as xr

    values = np.concatenate([np.asarray(r["values"], dtype=float).reshape(-1, len(spec.metrics)) for r in results])
    errors = np.array([e for r in results for e in r["errors"]], dtype=object)
    shape, dims = spec.shape, spec.dims
    data = {}
    for k, m in enumerate(spec.metrics):
        metric = metric_registry(spec.kind)[m.metric]
        attrs = {"units": metric.unit, "description": metric.description, "metric": m.metric}
        if m.window is not None:
            attrs["window"] = f"[{m.window[0]:g}, {m.window[1]:g}] s"
        data[m.name] = (dims, values[:, k].reshape(shape), attrs)
    data["error"] = (dims, errors.reshape(shape).astype(str), {"description": "why a point failed ('' if it ran)"})
    coords = {}
    for i, axis in enumerate(spec.axes):
        vals = np.array(axis.values, dtype=float if not isinstance(axis.values[0], str) else str)
        attrs = {"units": axis.unit, "key_paths": ", ".join(axis.paths)}
        coords[axis.name] = (("point",) if spec.mode == "zip" else (dims[i],), vals, attrs)
    attrs = {
        "sweep": spec.name,
        "description": spec.description,
        "base": spec.base_source,
        "mode": spec.mode,
        "seed": spec.seed,
        "fingerprint": spec.fingerprint(),
        "antagonist_version": __version__,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_outputs(spec: SweepSpec, ds, out: Path, *, figure: bool = True) -> list[Path]:
    """NetCDF, CSV and the figure of a sweep's dataset, each written atomically."""
    nc = out / f"{spec.name}.nc"
    with atomic_path(nc) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    csv = out / f"{spec.name}.csv"
    frame = ds.to_dataframe().reset_index()
    order = [a.name for a in spec.axes] + [m.name for m in spec.metrics] + ["error"]
    text = frame[order].to_csv(index=False, float_format="%.12g", lineterminator="\n")
    write_text(csv, text)
    files = [nc, csv]
    if figure:
        draw = SWEEP_FIGURES[spec.figure].draw if spec.figure else plot_sweep
        fig = draw(ds, spec)
        files += save_figure(fig, out / spec.name, formats=("png",))
    return files
