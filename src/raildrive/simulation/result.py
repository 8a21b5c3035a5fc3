"""The result of a simulation run: named time series with units, plus the run's metadata.

A :class:`Result` holds channels on one or two time bases: the recorded channels on ``time``
(the output rate) and, on request, full-rate electrical channels on ``time_fast`` (what the FFT
of PWM harmonics needs). Every channel has a unit and a description, by default from
:mod:`raildrive.notation`. It converts to an :class:`xarray.Dataset` and saves as NetCDF-4/HDF5
(h5netcdf engine), atomically.

Data types
----------
Floating-point channels are stored as float64. Boolean channels (flags) stay boolean and
integer channels become int64; both round-trip through the NetCDF file with their type
(xarray writes a boolean as int8 with ``dtype = "bool"``). Exports convert flags to 0/1.

File layout (format 1)
----------------------
Dimensions ``time`` and, if present, ``time_fast``, each a coordinate variable in seconds.
One variable per channel with attributes ``units`` (in the form of the CF conventions, which
UDUNITS-2 and pint's CF-aware registry ``cf_xarray.units`` parse: ``N m``, ``rad s-1``, ``1`` for
dimensionless) and ``long_name``; no
``_FillValue`` anywhere. Files written before the units took that form carry the readable form
(``N·m``); both load. In memory a result holds the readable form (:meth:`Result.unit`), as
terminals and figures show it. A channel recorded on both time bases (``M_e`` at the output rate and at full rate)
keeps its name on ``time``; its full-rate variable is named ``<name>_fast`` and carries the
attribute ``raildrive_channel = <name>``. Arrays of more than :data:`COMPRESS_ABOVE` samples
are zlib-compressed with shuffle.
Global attributes: the metadata (strings and numbers as they are; dicts, lists, booleans and
``None`` as JSON strings, listed in ``raildrive_json_attrs``) and ``raildrive_result_format``.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import __version__
from ..errors import InputError
from ..notation import COORDINATES, channel_info
from ..units import cf_unit, pretty_unit

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["COMPRESS_ABOVE", "FAST_SUFFIX", "FORMAT_VERSION", "Result"]

FORMAT_VERSION = 1
FORMAT_ATTR = "raildrive_result_format"
JSON_ATTR = "raildrive_json_attrs"
_RESERVED_ATTRS = frozenset({FORMAT_ATTR, JSON_ATTR, "_NCProperties"})
COMPRESS_ABOVE = 100_000  # samples; smaller arrays are stored uncompressed (faster, no gain)
# zlib level 1 with shuffle: the 27.6 s acceleration (51 channels at 10 kHz) saves in 2.6 s to 65.1 MB, against
# 3.9 s and 64.4 MB at level 4 and 0.6 s and 115 MB uncompressed (measured on the 2-core development machine)
_COMPRESSION = {"zlib": True, "complevel": 1, "shuffle": True}
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_FLAG_CHANNELS = ("antislip_active", "oscillation_detected")


def _base(name: str) -> str:
    """A drive channel's name without its axle suffix (``M_e_3`` -> ``M_e``; single-drive names unchanged)."""
    head, _, tail = name.rpartition("_")
    return head if head and tail.isdigit() else name
FAST_SUFFIX = "_fast"  # variable-name suffix of a full-rate channel that is also on ``time``


def _as_time(values: Any, name: str) -> np.ndarray:
    t = np.asarray(values, dtype=np.float64)
    if t.ndim != 1:
        raise InputError(f"'{name}' must be a 1-D array, got shape {t.shape}")
    if t.size and not np.all(np.isfinite(t)):
        raise InputError(f"'{name}' contains NaN or infinite values")
    if t.size > 1 and np.any(np.diff(t) < 0):
        raise InputError(f"'{name}' must be non-decreasing")
    return t


def _as_channel(name: str, values: Any, n: int, base: str) -> np.ndarray:
    if not isinstance(name, str) or not _NAME.match(name):
        raise InputError(f"channel name {name!r} must start with a letter and hold only letters, digits, '_'")
    a = np.asarray(values)
    if a.ndim != 1:
        raise InputError(f"channel '{name}' must be 1-D, got shape {a.shape}")
    if a.shape[0] != n:
        raise InputError(f"channel '{name}' has {a.shape[0]} samples but its time base '{base}' has {n}")
    kind = a.dtype.kind
    if kind == "f":
        return a.astype(np.float64, copy=False)
    if kind == "b":
        return a
    if kind in "iu":
        return a.astype(np.int64, copy=False)
    raise InputError(f"channel '{name}' has unsupported dtype {a.dtype} (use float, int or bool)")


def _read_attrs(
    name: str, attrs: Mapping[str, Any], units: dict[str, str], descriptions: dict[str, str]
) -> None:
    if "units" in attrs:
        units[name] = str(attrs["units"])
    if "long_name" in attrs:
        descriptions[name] = str(attrs["long_name"])


def _plain(value: Any) -> Any:
    """numpy scalars and arrays to plain Python values."""
    if isinstance(value, np.ndarray):
        return value.item() if value.shape == () else value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _check_metadata(metadata: Mapping[str, Any] | None) -> dict[str, Any]:
    meta: dict[str, Any] = {}
    for key, value in (metadata or {}).items():
        if not isinstance(key, str) or not _NAME.match(key):
            raise InputError(f"metadata key {key!r} must start with a letter and hold letters, digits, '_'")
        if key in _RESERVED_ATTRS:
            raise InputError(f"metadata key '{key}' is reserved for the file format")
        value = _plain(value)
        try:
            json.dumps(value)
        except (TypeError, ValueError) as exc:
            raise InputError(f"metadata '{key}' is not JSON-serialisable: {exc}") from exc
        meta[key] = value
    return meta


class Result:
    """Time series of one simulation run with units, descriptions and metadata.

    Parameters
    ----------
    time : array_like
        1-D, non-decreasing sample times of ``channels`` (s); stored as float64.
    channels : mapping of str to array_like
        Channel name -> 1-D array on ``time``. Names follow :mod:`raildrive.notation`.
    time_fast : array_like, optional
        Sample times of the full-rate electrical channels (s).
    fast_channels : mapping of str to array_like, optional
        Channel name -> 1-D array on ``time_fast``. A name may also be a channel on ``time``
        (the same quantity at full rate); it then shares the unit and description, ``r[name]``
        gives the output-rate series and :meth:`fast` the full-rate one.
    metadata : mapping, optional
        Run information: ``raildrive_version``, ``parameters_toml``, ``scenario_toml``,
        ``solver`` (dict), ``wall_time_s``, ``simulated_s``, ``params_name``, ``scenario_name``,
        ``created`` (ISO 8601, UTC) and free extra keys (identifier-like names, JSON-serialisable
        values). ``raildrive_version`` and ``created`` default to now; ``simulated_s`` to the span
        of the time bases.
    units, descriptions : mapping of str to str, optional
        Explicit unit / description per channel; the default comes from
        :func:`raildrive.notation.channel_info`. A channel that the notation does not know needs
        an explicit unit.

    Notes
    -----
    Arrays that already are float64 (or bool, int64) are kept without copying: do not modify them
    after handing them over.
    """

    def __init__(
        self,
        time: Any,
        channels: Mapping[str, Any],
        *,
        time_fast: Any = None,
        fast_channels: Mapping[str, Any] | None = None,
        metadata: Mapping[str, Any] | None = None,
        units: Mapping[str, str] | None = None,
        descriptions: Mapping[str, str] | None = None,
    ):
        self.time = _as_time(time, "time")
        if fast_channels and time_fast is None:
            raise InputError("fast_channels given without time_fast")
        self.time_fast = None if time_fast is None else _as_time(time_fast, "time_fast")
        self._channels: dict[str, np.ndarray] = {}
        self._fast: dict[str, np.ndarray] = {}
        for store, data, t, base in (
            (self._channels, channels, self.time, "time"),
            (self._fast, fast_channels or {}, self.time_fast, "time_fast"),
        ):
            for name, values in data.items():
                if name in COORDINATES:
                    raise InputError(f"'{name}' is the name of a time coordinate, not a channel")
                store[name] = _as_channel(name, values, t.size, base)
        self._variables = self._variable_names()
        self._units: dict[str, str] = {}
        self._descriptions: dict[str, str] = {}
        units, descriptions = dict(units or {}), dict(descriptions or {})
        known = set(self._channels) | set(self._fast) | set(COORDINATES)
        for extra in sorted((set(units) | set(descriptions)) - known):
            raise InputError(f"unit or description given for '{extra}', which is not a channel")
        for name in [*COORDINATES, *self._channels, *self._fast]:
            try:
                info = channel_info(name)
            except KeyError:
                if name not in units:
                    raise InputError(
                        f"channel '{name}' is not in raildrive.notation: give its unit "
                        f"(units={{'{name}': ...}}) or register the name"
                    ) from None
                info = None
            self._units[name] = pretty_unit(str(units[name]) if name in units else info.unit)
            self._descriptions[name] = (
                str(descriptions[name]) if name in descriptions else (info.description if info else "")
            )
        meta = _check_metadata(metadata)
        meta.setdefault("raildrive_version", __version__)
        meta.setdefault("created", datetime.now(UTC).isoformat(timespec="seconds"))
        if "simulated_s" not in meta:
            spans = [t[-1] - t[0] for t in (self.time, self.time_fast) if t is not None and t.size]
            meta["simulated_s"] = float(max(spans)) if spans else 0.0
        self.metadata: dict[str, Any] = meta

    def _variable_names(self) -> dict[str, tuple[str, bool]]:
        """Dataset variable name -> (channel, on the fast base); fast duplicates get ``_fast``."""
        out: dict[str, tuple[str, bool]] = {n: (n, False) for n in self._channels}
        for name in self._fast:
            var = f"{name}{FAST_SUFFIX}" if name in self._channels else name
            if var in out or var in COORDINATES:
                raise InputError(
                    f"fast channel '{name}' would be stored as '{var}', which is already a channel name"
                )
            out[var] = (name, True)
        return out

    # -- access ---------------------------------------------------------------

    @property
    def names(self) -> list[str]:
        """Names of the channels on ``time``, in recording order."""
        return list(self._channels)

    @property
    def fast_names(self) -> list[str]:
        """Names of the channels on ``time_fast``, in recording order."""
        return list(self._fast)

    def __getitem__(self, name: str) -> np.ndarray:
        """The series of a channel: the output-rate one if the name is on both time bases."""
        if name in self._channels:
            return self._channels[name]
        if name in self._fast:
            return self._fast[name]
        available = ", ".join(self.names + self.fast_names)
        raise KeyError(f"no channel {name!r} in this result (channels: {available})")

    def __contains__(self, name: object) -> bool:
        return name in self._channels or name in self._fast

    def fast(self, name: str) -> np.ndarray:
        """The full-rate series of a channel on ``time_fast``."""
        try:
            return self._fast[name]
        except KeyError:
            raise KeyError(f"no fast channel {name!r} (fast channels: {', '.join(self._fast)})") from None

    def time_of(self, name: str, *, fast: bool = False) -> np.ndarray:
        """The time array (s) of ``self[name]``, or of ``self.fast(name)`` if ``fast``."""
        if fast:
            self.fast(name)
            return self.time_fast
        if name in self._channels:
            return self.time
        if name in self._fast:
            return self.time_fast
        raise KeyError(f"no channel {name!r} in this result")

    @property
    def variables(self) -> list[str]:
        """Unique series names as in the Dataset / file: channels, then ``<name>_fast`` duplicates."""
        return list(self._variables)

    def series(self, key: str) -> tuple[np.ndarray, np.ndarray, str]:
        """``(time, values, channel)`` for a channel name or a variable name such as ``M_e_fast``."""
        if key in self:
            return self.time_of(key), self[key], key
        if key in self._variables:
            name, _ = self._variables[key]
            return self.time_fast, self._fast[name], name
        raise KeyError(f"no channel {key!r} in this result (available: {', '.join(self._variables)})")

    def unit(self, name: str) -> str:
        """SI unit of a channel or time coordinate, readable (``"N·m"``, ``"-"`` for dimensionless).

        :func:`raildrive.units.cf_unit` gives the form files carry (``"N m"``, ``"1"``).
        """
        try:
            return self._units[name]
        except KeyError:
            raise KeyError(f"no channel {name!r} in this result") from None

    def description(self, name: str) -> str:
        """Description of a channel or time coordinate."""
        try:
            return self._descriptions[name]
        except KeyError:
            raise KeyError(f"no channel {name!r} in this result") from None

    def __repr__(self) -> str:
        fast = "" if self.time_fast is None else f", {len(self._fast)} fast channels x {self.time_fast.size}"
        return f"<Result {len(self._channels)} channels x {self.time.size} samples{fast}>"

    # -- xarray / NetCDF --------------------------------------------------------

    def _encoding(self) -> dict[str, dict[str, Any]]:
        enc: dict[str, dict[str, Any]] = {}
        series = [
            (var, (self._fast if fast else self._channels)[n]) for var, (n, fast) in self._variables.items()
        ]
        for name, arr in [("time", self.time), ("time_fast", self.time_fast), *series]:
            if arr is None:
                continue
            e: dict[str, Any] = {"_FillValue": None}
            if arr.size > COMPRESS_ABOVE:
                e.update(_COMPRESSION)
            enc[name] = e
        return enc

    def to_xarray(self) -> xr.Dataset:
        """The result as an :class:`xarray.Dataset`.

        Returns
        -------
        xarray.Dataset
            Dimensions ``time`` (and ``time_fast``), one variable per channel with attributes
            ``units`` and ``long_name``; global attributes from the metadata (dicts, lists,
            booleans and ``None`` as JSON strings). Each variable's ``encoding`` carries no
            ``_FillValue`` (and zlib for large arrays), so ``ds.to_netcdf`` writes a clean file.
        """
        import xarray as xr

        def attrs(name: str) -> dict[str, str]:
            return {"units": cf_unit(self._units[name]), "long_name": self._descriptions[name]}

        coords = {"time": ("time", self.time, attrs("time"))}
        if self.time_fast is not None:
            coords["time_fast"] = ("time_fast", self.time_fast, attrs("time_fast"))
        data = {}
        for var, (name, fast) in self._variables.items():
            if fast:
                extra = {"raildrive_channel": name} if var != name else {}
                data[var] = ("time_fast", self._fast[name], {**attrs(name), **extra})
            else:
                data[var] = ("time", self._channels[name], attrs(name))
        gattrs: dict[str, Any] = {}
        json_keys = []
        for key, value in self.metadata.items():
            if isinstance(value, str | float) or (
                isinstance(value, int) and not isinstance(value, bool) and -(2**63) <= value < 2**63
            ):
                gattrs[key] = value
            else:
                gattrs[key] = json.dumps(value)
                json_keys.append(key)
        gattrs[JSON_ATTR] = json.dumps(json_keys)
        gattrs[FORMAT_ATTR] = FORMAT_VERSION
        ds = xr.Dataset(data, coords=coords, attrs=gattrs)
        for name, enc in self._encoding().items():
            ds.variables[name].encoding = dict(enc)
        return ds

    @classmethod
    def from_xarray(cls, ds: xr.Dataset) -> Result:
        """Build a result from a dataset of the layout written by :meth:`to_xarray`.

        Raises
        ------
        InputError
            If the dataset has no ``time`` coordinate or a variable on another dimension.
        """
        if "time" not in ds.variables:
            raise InputError("not a raildrive result: no 'time' coordinate")
        time = np.asarray(ds["time"].values)
        time_fast = np.asarray(ds["time_fast"].values) if "time_fast" in ds.variables else None
        channels: dict[str, np.ndarray] = {}
        fast: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        descriptions: dict[str, str] = {}
        for key in ("time", "time_fast"):
            if key in ds.variables:
                _read_attrs(key, ds[key].attrs, units, descriptions)
        for var_name, var in ds.data_vars.items():
            name = str(var.attrs.get("raildrive_channel", var_name))
            if var.dims == ("time",):
                channels[name] = np.asarray(var.values)
            elif var.dims == ("time_fast",):
                fast[name] = np.asarray(var.values)
            else:
                raise InputError(
                    f"variable '{var_name}' has dimensions {var.dims}; expected ('time',) or ('time_fast',)"
                )
            _read_attrs(name, var.attrs, units, descriptions)
        json_keys = set(json.loads(ds.attrs.get(JSON_ATTR, "[]")))
        metadata: dict[str, Any] = {}
        for key, value in ds.attrs.items():
            if key in _RESERVED_ATTRS:
                continue
            value = _plain(value)
            if key in json_keys:
                value = json.loads(value)
            metadata[str(key)] = value
        return cls(
            time,
            channels,
            time_fast=time_fast,
            fast_channels=fast,
            metadata=metadata,
            units=units,
            descriptions=descriptions,
        )

    def save(self, path: str | os.PathLike) -> Path:
        """Write the result as NetCDF-4/HDF5 (h5netcdf engine), atomically, file mode 0644.

        The file is written to a temporary file in the same folder, fsynced and renamed over
        ``path``: an interrupted write leaves the previous file (or none) and no temporary file; a
        writer killed outright (``kill -9``) leaves its temporary, which the next write into the
        folder removes (:mod:`raildrive.io._atomic`).
        Overwriting a file that this process has open lazily works (the rename replaces the
        directory entry; the open handle keeps the old data).

        Parameters
        ----------
        path : str or os.PathLike
            Target file, conventionally ``*.nc``. Missing parent folders are created.

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        InputError
            If the output folder cannot be created or written (the message names it).
        """
        from ..io._atomic import atomic_output

        path = Path(path)
        ds = self.to_xarray()
        with atomic_output(path) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf", encoding=self._encoding())
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> Result:
        """Read a result file written by :meth:`save`, fully into memory; the file is closed.

        Raises
        ------
        InputError
            If the file is missing, not NetCDF-4/HDF5, or not a raildrive result.
        """
        import xarray as xr

        path = Path(path)
        if path.is_dir():
            raise InputError("is a folder, not a result file", file=str(path))
        if not path.is_file():
            raise InputError("no such result file", file=str(path))
        try:
            with xr.open_dataset(path, engine="h5netcdf", decode_times=False, decode_timedelta=False) as ds:
                fmt = ds.attrs.get(FORMAT_ATTR)
                if fmt is None:
                    reason = f"not a raildrive result file (no '{FORMAT_ATTR}' attribute)"
                    raise InputError(reason, file=str(path))
                if int(fmt) > FORMAT_VERSION:
                    raise InputError(
                        f"result format {int(fmt)} is newer than this raildrive ({__version__}) reads "
                        f"(format {FORMAT_VERSION}): update raildrive",
                        file=str(path),
                    )
                ds.load()
                return cls.from_xarray(ds)
        except InputError as exc:
            if exc.file is None:
                raise InputError(exc.reason, file=str(path)) from exc
            raise
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"cannot read as a NetCDF-4/HDF5 result file ({exc})", file=str(path)) from exc

    # -- summary ----------------------------------------------------------------

    def summary(self) -> dict[str, Any]:
        """A few numbers about the run, JSON-ready (the shape of ``raildrive run --json``).

        Returns
        -------
        dict
            ``simulated_s`` (s), ``wall_s`` (s, None if unknown), ``realtime_factor``
            (simulated / wall time, None if unknown), ``samples``, ``fast_samples`` and
            ``metrics``: ``v_final`` (m/s), ``x_final`` (m), ``max_abs_<channel>`` for every
            ``torque_*``, ``twist_*`` channel, ``M_e`` and the coupler force ``F_c`` (in the channel's
            unit), ``min_<channel>`` for every wheel load ``Q_*`` (N), and ``<flag>_first_s`` (s, None
            if never set) for ``antislip_active`` and ``oscillation_detected``. On a locomotive the drive
            and wheel channels carry the axle (``M_e_1``, ``Q_W1_2``, ``antislip_active_3_first_s``).
        """
        sim = self.metadata.get("simulated_s")
        wall = self.metadata.get("wall_time_s")
        sim = float(sim) if isinstance(sim, int | float) else None
        wall = float(wall) if isinstance(wall, int | float) and not isinstance(wall, bool) else None
        known = sim is not None and wall is not None and wall > 0 and math.isfinite(wall)
        rtf = sim / wall if known else None
        metrics: dict[str, Any] = {}
        for name in ("v", "x"):
            if name in self and self[name].size:
                metrics[f"{name}_final"] = float(self[name][-1])
        for name, fast in self._variables.values():  # the larger of both bases' peaks
            a = self._fast[name] if fast else self._channels[name]
            if not a.size:
                continue
            if name.startswith(("torque_", "twist_")) or _base(name) == "M_e" or name == "F_c":
                peak = float(np.max(np.abs(a)))
                key = f"max_abs_{name}"
                metrics[key] = max(peak, metrics.get(key, peak))
            elif name.startswith("Q_"):
                low = float(np.min(a))
                key = f"min_{name}"
                metrics[key] = min(low, metrics.get(key, low))
        for name in self._variables:
            if _base(name) in _FLAG_CHANNELS:
                on = np.flatnonzero(self[name] != 0)
                metrics[f"{name}_first_s"] = float(self.time_of(name)[on[0]]) if on.size else None
        return {
            "simulated_s": sim,
            "wall_s": wall,
            "realtime_factor": rtf,
            "samples": int(self.time.size),
            "fast_samples": 0 if self.time_fast is None else int(self.time_fast.size),
            "metrics": metrics,
        }
