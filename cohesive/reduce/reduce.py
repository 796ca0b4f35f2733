"""A run of another code reduced to one table row, with the same analysis as this project's DEM rows.

    table, records = reduce_files(["runs/a/log.lammps", "runs/b/log.lammps"], load_spec("map.toml"))

For each file (cohesive.reduce.readers) the map (cohesive.reduce.reduce_spec) selects the samples (LAMMPS runs,
a query), takes the run's conditions (its own values where the map says "${name}") and maps its columns to the
roles strain (or time), P, tau and optionally phi, H, Z.  Then, as in dem.result.analyse:

1. the steady window (dem.stationarity.steady_window) is searched in mu (dem.result.monitored_series) and,
   if mapped, phi and H, each tested on its own with the DEM's tests and thresholds: converged block
   errors on both halves, no trend beyond dem.result.DRIFT_TOLERANCES per dem.result.TOLERANCE_STRAIN, a
   span of at least `min_window` strain; the row says which are steady (steady_mu, steady_phi, steady_H);
2. over the window: mu = <tau>/<P> with its delta-method block error (dem.stationarity.ratio_mean), block means
   of P, tau, phi, H, Z;
3. I, C, K at the measured <P> (rheology.numbers.dimensional_numbers, with the contact law named) and at
   the imposed pressure beside them; the conversion is written into the row (`conversion`);
4. the flow is "unresolved" (homogeneous = False): the seed's Delta v needs velocity profiles, which a
   time series does not hold; a user who knows the flows are homogeneous says so (`assume_homogeneous`),
   and the row records it (`homogeneity`).

The window starts where mu's transient ends (start_from mu), so the verdict on mu does not depend on
whether phi or H is mapped; `steady` is every quantity's verdict together and `steady_decided_by` names
the failed tests per quantity; `steady_verdict` says in plain words which test failed and why (H's trend
with <P> against the imposed pressure, the barostat's mirror of it), and a window whose block errors did
not converge says that the series is too sparse and names the denser file the log writes (a
`fix ave/time ... file`), if any.

A series too short for a steady window (fewer than MIN_SAMPLES samples, or less than `min_window`
strain) raises; a long enough one that is not steady gives a row with steady = False and the tests that
failed (steady_decided_by), as the DEM's own rows do.
"""
from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from dem.result import DRIFT_TOLERANCES, MONITORED, TOLERANCE_STRAIN, monitored_series
from dem.stationarity import MIN_EFFECTIVE_SAMPLES, block_mean, ratio_mean, statistical_inefficiency, steady_window
from rheology.domain import DataError
from rheology.numbers import cohesion_energy_number, dimensional_numbers, dissipation_coefficient
from rheology.provenance import atomic_write_csv, atomic_write_json, atomic_write_parquet, provenance
from rheology.table import check_unique_rows, validate_table

from .readers import Series, read_series
from .reduce_spec import ReduceSpec, RunConditions, to_system

MIN_SAMPLES = 32  # dem.stationarity.steady_window's default min_samples
PRESSURE_MISMATCH = 2.0  # <P>/P0 beyond this factor (either way): the stress columns are in other units
OPTIONAL_ROLES = ("phi", "H", "Z")


@dataclass
class Reduction:
    """One run reduced: its window, averages, numbers and table row.

    Attributes
    ----------
    source : str
        The file reduced, as named in messages and in the row's ``source``.
    samples : pandas.DataFrame
        strain, P, tau and the optional roles, one row per selected sample, in the run's system of units.
    window : dem.stationarity.SteadyWindow
        The steady window and its tests.
    averages : dict
        ``role -> dem.stationarity.BlockMean`` over the window; ``"mu"`` is <tau>/<P>.
    conditions : RunConditions
        The run's conditions, in its system's base units.
    row : dict
        The table row (rheology.table schema).
    warnings : tuple of str
        One line each: a sparse series (and the denser file to use), a guessed condition.
    """

    source: str
    samples: pd.DataFrame  # strain, P, tau and the optional roles, one row per selected sample
    window: object  # dem.stationarity.SteadyWindow
    averages: dict  # role -> dem.stationarity.BlockMean over the window; "mu" = <tau>/<P>
    conditions: RunConditions
    row: dict
    warnings: tuple = ()  # one line each: a sparse series (and the denser file to use), a guessed condition

    def summary(self) -> str:
        """One line: the source, mu with its error, phi if mapped, I, C, K, the steady verdict and the window.

        Returns
        -------
        str
        """
        mu, r = self.averages["mu"], self.row
        phi = f", phi = {r['phi']:.4f} +- {r['phi_err']:.4f}" if "phi" in r else ""
        return (f"{self.source}: mu = {mu.mean:.4f} +- {mu.error:.4f}{phi}, I = {r['I']:.4g}, C = {r['C']:.4g}, "
                f"K = {r['K']:.3g}; {r['steady_verdict']}; window strain {r['window_strain']:.3g}")


WHAT = {"mu": "mu (tau/P)", "phi": "the packing fraction phi", "H": "the cell height H"}


def _and(items) -> str:
    items = list(items)
    return ", ".join(items[:-1]) + " and " + items[-1] if len(items) > 1 else "".join(items)


def plain_verdict(window) -> list[str]:
    """The failed tests of a dem.stationarity.SteadyWindow in plain words, one phrase each (the test keys
    "length" and "<kind>:<quantity>"; H's trend carries <P> against P0, the barostat's mirror of it).

    Parameters
    ----------
    window : dem.stationarity.SteadyWindow

    Returns
    -------
    list of str
        One phrase per failed test, in the window's order of tests; empty when every test passed.
    """
    n = window.stop - window.start
    words = []
    for test, result in window.tests.items():
        if result["passed"]:
            continue
        kind, _, name = test.partition(":")
        what = WHAT.get(name, name)
        if kind == "converged":
            found = re.search(r"not converged on the (.+?) half", result["detail"])
            halves = found.group(1) if found else "first or second"
            words.append(f"{what}'s block error did not converge on the {halves} "
                         f"{'halves' if ' and ' in halves else 'half'}: {n} samples in the window, too few for its "
                         f"correlation time")
        elif kind == "length":
            words.append(f"the window is too short: {result['detail']}")
        elif kind == "halves":
            words.append(f"{what}'s two half-means differ: {result['detail']}")
        elif kind == "trend":
            words.append(f"{what} still drifts: {result['detail']}")
        else:
            words.append(f"{test}: {result['detail']}")
    return words


def steady_verdict(window) -> str:
    """The verdict of a dem.stationarity.SteadyWindow in plain words: steady, or which tests failed and why,
    and which quantities are steady on their own tests even so (their steady_<q> columns).

    Parameters
    ----------
    window : dem.stationarity.SteadyWindow

    Returns
    -------
    str
        ``"steady (all tests passed on ...)"`` or ``"NOT steady: ..."`` (:func:`plain_verdict`).
    """
    tested = _and(WHAT.get(q, q) for q in window.quantities)
    if window.steady:
        return f"steady (all tests passed on {tested})"
    text = f"NOT steady: {'; '.join(plain_verdict(window))}"
    own = [q for q in window.quantities if window.steady_for(q)]
    if own:
        text += (f" ({', '.join(f'steady_{q} = True' for q in own)}: {_and(WHAT.get(q, q) for q in own)} "
                 f"pass{'es' if len(own) == 1 else ''} {'its' if len(own) == 1 else 'their'} own tests over the "
                 f"window)")
    return text


def sparse_warning(series, window, mu, denser=()) -> str | None:
    """A line when the window holds too few samples for converged block errors on both of its halves
    (MIN_EFFECTIVE_SAMPLES effectively independent samples each): the series is sparse; names the denser
    file the log writes, if any.

    Parameters
    ----------
    series : pandas.DataFrame
        The monitored series (dem.result.monitored_series).
    window : dem.stationarity.SteadyWindow
        Its steady window.
    mu : dem.stationarity.BlockMean
        mu's mean over the window (its ``converged`` flag).
    denser : sequence of str
        The fix ave/time files the log writes.

    Returns
    -------
    str or None
        The warning, with the samples needed (from the largest statistical inefficiency of mu and of each
        series whose convergence test failed) and the advice; None when the window holds enough.
    """
    part = series.iloc[window.start:]
    # mu's error is the one reported; another series counts only where its drift mattered (its converged
    # test failed: a negligible drift passes it)
    unconverged = [q for q in window.quantities
                   if not window.tests.get(f"converged:{q}", {"passed": True})["passed"]]
    counted = ["mu"] + [q for q in unconverged if q != "mu"]
    g = {q: statistical_inefficiency(part[q].to_numpy()) for q in counted}
    worst = max(g, key=g.get)
    needed = int(np.ceil(2 * MIN_EFFECTIVE_SAMPLES * g[worst]))
    if mu.converged and len(part) >= needed and not unconverged:
        return None
    advice = (f"reduce the denser file this run wrote instead (its fix ave/time): {', '.join(denser)}" if denser else
              "write the series more often (a smaller thermo interval, or a fix ave/time file) or run longer")
    return (f"sparse series: {len(part)} samples in the steady window, {len(part) / g[worst]:.0f} of them "
            f"independent (statistical inefficiency g = {g[worst]:.1f} for {worst}); converged block errors on "
            f"both halves need about {needed} ({MIN_EFFECTIVE_SAMPLES} independent per half): {advice}")


def evaluate(frame: pd.DataFrame, expression: str, role: str, source: str) -> np.ndarray:
    """The column, negated column ("-name") or pandas expression `expression` of `frame` as floats.

    Parameters
    ----------
    frame : pandas.DataFrame
        The selected samples.
    expression : str
        A column name, ``"-name"``, or an expression of ``DataFrame.eval``.
    role : str
        The role it is mapped to (strain, P, tau, ...), for the message.
    source : str
        The file, for the message.

    Returns
    -------
    numpy.ndarray
        One float per row of `frame` (NaN where a value is not a number).

    Raises
    ------
    DataError
        A missing column, an expression that cannot be evaluated, or one that is not a column of the samples.
    """
    if expression in frame.columns:
        values = frame[expression]
    elif expression.startswith("-") and expression[1:].strip() in frame.columns:
        values = -frame[expression[1:].strip()]
    else:
        try:
            values = frame.eval(expression, engine="python")
        except Exception as exc:
            if type(exc).__name__ == "UndefinedVariableError" or isinstance(exc, KeyError):
                raise DataError(f"{source}: missing column {expression!r} (mapped to {role}); the file has: "
                                 f"{list(frame.columns)}") from None
            raise DataError(f"{source}: cannot evaluate {expression!r} (mapped to {role}): {exc}") from None
    values = pd.to_numeric(pd.Series(values), errors="coerce").to_numpy(dtype=float)
    if values.shape != (len(frame),):
        raise DataError(f"{source}: {expression!r} (mapped to {role}) is not a column of the samples")
    return values


def select_samples(series: Series, spec: ReduceSpec) -> pd.DataFrame:
    """The rows of `series` that the map selects (`runs` of a LAMMPS log, then `where`).

    Parameters
    ----------
    series : Series
        The file's samples.
    spec : ReduceSpec
        The map (its ``runs`` and ``where``).

    Returns
    -------
    pandas.DataFrame
        The selected rows, indexed from 0.

    Raises
    ------
    DataError
        `runs` on a file without thermo sections, a `where` that is no condition, or a selection left empty.
    """
    source, frame = str(series.path), series.frame
    if spec.runs is not None:
        if "run" not in frame.columns:
            raise DataError(f"{source}: `runs` selects thermo sections of a LAMMPS log; this {series.format} file "
                             f"has none (use `where`)")
        frame = frame[frame["run"].isin(spec.runs)]
        if frame.empty:
            raise DataError(f"{source}: no samples in runs {list(spec.runs)}; the log has runs "
                             f"{sorted(series.frame['run'].unique().tolist())}")
    if spec.where:
        try:
            mask = frame.eval(spec.where, engine="python")
        except Exception as exc:  # the reason in one short line (pandas may print a whole column into it)
            reason = " ".join(str(exc).split()) or type(exc).__name__
            reason = reason if len(reason) <= 160 else reason[:157] + "..."
            columns = ", ".join(map(str, frame.columns[:12])) + (", ..." if len(frame.columns) > 12 else "")
            raise DataError(f"{source}: where = {spec.where!r} cannot be applied ({type(exc).__name__}: "
                            f"{reason}); it must be a condition on the columns {columns}") from None
        if not (isinstance(mask, pd.Series) and pd.api.types.is_bool_dtype(mask.dtype)):
            got = mask.dtype if isinstance(mask, pd.Series) else type(mask).__name__
            raise DataError(f"{source}: where = {spec.where!r} is not a condition: it gives {got} values, not "
                            f"True or False per sample (e.g. where = \"Strain >= 3\")")
        frame = frame[mask.to_numpy()]
        if frame.empty:
            raise DataError(f"{source}: where = {spec.where!r} leaves no sample")
    return frame.reset_index(drop=True)


def file_value(series: Series, frame: pd.DataFrame):
    """lookup(name) for "${name}" in a map: the log's variable `name`, or the column `name` of the selected
    samples when it is constant; None otherwise.

    Parameters
    ----------
    series : Series
        The file read (its ``meta["variables"]``).
    frame : pandas.DataFrame
        The selected samples.

    Returns
    -------
    callable
        ``lookup(name) -> float or None``.
    """
    def lookup(name):
        if name in series.meta.get("variables", {}):
            return series.meta["variables"][name]
        if name in frame.columns:
            values = pd.to_numeric(frame[name], errors="coerce").to_numpy(dtype=float)
            if values.size and np.isfinite(values).all() and np.all(values == values[0]):
                return float(values[0])
        return None
    return lookup


def mapped_samples(frame: pd.DataFrame, spec: ReduceSpec, conditions: RunConditions, source: str) -> pd.DataFrame:
    """The selected samples with the columns strain, P, tau and the mapped optional roles.

    P, tau and time with [column_units] are converted to the system's base units; without a strain column,
    the strain is the shear rate times the time since the first sample.

    Parameters
    ----------
    frame : pandas.DataFrame
        The selected samples (:func:`select_samples`).
    spec : ReduceSpec
        The map (its ``columns`` and ``column_units``).
    conditions : RunConditions
        The run's conditions (units, dimension, shear rate).
    source : str
        The file, for the message.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    DataError
        A value that is not finite, or a strain that does not increase.
    """
    out = {role: evaluate(frame, expression, role, source) for role, expression in spec.columns.items()}
    for role in ("P", "tau", "time"):
        if role in out and role in spec.column_units:
            scale = to_system(role, 1.0, conditions.units, conditions.dimension, unit=spec.column_units[role])
            out[role] = out[role] * scale
    if "strain" not in out:
        out["strain"] = conditions.shear_rate * (out["time"] - out["time"][0])
    samples = pd.DataFrame({role: out[role] for role in ("strain", "P", "tau") + OPTIONAL_ROLES if role in out})
    for role in samples.columns:
        finite = np.isfinite(samples[role].to_numpy())
        if not finite.all():
            raise DataError(f"{source}: {role} ({spec.columns.get(role, 'from time')}) is not a finite number at "
                             f"sample {int(np.argmin(finite))} of the selection")
    steps = np.diff(samples["strain"].to_numpy())
    if (steps <= 0).any():
        raise DataError(f"{source}: the strain does not increase at sample {int(np.argmax(steps <= 0)) + 1} of the "
                         f"selection (several runs or a restart: select one with `runs` or `where`)")
    return samples


def conversion_text(c: RunConditions, P) -> str:
    """The conversion (dimensional inputs -> I, C, K) in one line, for the row's provenance.

    Parameters
    ----------
    c : RunConditions
        The run's conditions.
    P : float
        The pressure the numbers are taken at (the measured <P>), in the system's base units.

    Returns
    -------
    str
    """
    cyl = " with P = P_line/d, rho = rho_area/d (2D)" if c.dimension == 2 else ""
    softness = "K = <P> d/k" if c.contact_law == "hookean" else "K = <P>/E*"
    stiffness = f"k = {c.k:.6g}" if c.contact_law == "hookean" else f"E* = {c.E_star:.6g}"
    system = "reduced units" if c.units == "lj" else f"{c.units} base units"
    return (f"{c.contact_law} contact, {c.dimension}D: I = gdot d (rho/<P>)^(1/2), C = f0/(<P> d^2), {softness}{cyl}; "
            f"gdot = {c.shear_rate:.6g}, d = {c.d:.6g}, rho = {c.rho:.6g}, {stiffness}, f0 = {c.f0:.6g}, "
            f"<P> = {P:.6g} ({system}; rheology.numbers.dimensional_numbers)")


def _numbers(c: RunConditions, P):
    return dimensional_numbers(c.shear_rate, P, d=c.d, rho=c.rho, f0=c.f0, law=c.contact_law, k=c.k,
                               E_star=c.E_star, dimension=c.dimension)


def reduce_samples(samples: pd.DataFrame, conditions: RunConditions, *, min_window=5.0, assume_homogeneous=False,
                   source="series", denser=()) -> Reduction:
    """Steps 1-4 of the module docstring on mapped samples (strain, P, tau and optional phi, H, Z).

    Parameters
    ----------
    samples : pandas.DataFrame
        The mapped samples (:func:`mapped_samples`).
    conditions : RunConditions
        The run's conditions.
    min_window : float
        Strain the steady window must span.
    assume_homogeneous : bool
        The user says the flow is homogeneous (banding_class "homogeneous" instead of "unresolved").
    source : str
        The file, for messages and the row's ``source``.
    denser : sequence of str
        The fix ave/time files the log writes, named by a sparse-series warning.

    Returns
    -------
    Reduction

    Raises
    ------
    DataError
        Fewer than MIN_SAMPLES samples or less than `min_window` strain, a mean P <= 0, or a mean P more than
        PRESSURE_MISMATCH times off the imposed pressure (stress columns in other units).
    """
    n = len(samples)
    span = float(samples["strain"].iloc[-1] - samples["strain"].iloc[0]) if n else 0.0
    if n < MIN_SAMPLES or span < min_window:
        raise DataError(f"{source}: the series is too short for a steady window: {n} samples over strain {span:.3g}; "
                         f"at least {MIN_SAMPLES} samples and min_window = {min_window:g} strain are needed (run "
                         f"longer, or pass a smaller min_window)")
    P0 = conditions.pressure
    series = monitored_series(samples)
    names = tuple(m for m in MONITORED if m in samples or m == "mu")
    window = steady_window(series, names=names, tolerances=DRIFT_TOLERANCES, tolerance_strain=TOLERANCE_STRAIN,
                           strain="strain", min_strain=min_window,
                           pressure="P" if P0 is not None and "H" in samples else None, target_pressure=P0,
                           start_from=("mu",))
    part = samples.iloc[window.start:]
    averages = {"mu": ratio_mean(part["tau"].to_numpy(), part["P"].to_numpy())}
    averages.update({role: block_mean(part[role].to_numpy()) for role in samples.columns if role != "strain"})
    P = averages["P"]
    if P.mean <= 0:
        raise DataError(f"{source}: the mean P over the window is {P.mean:.3g} <= 0: P must be the normal stress, "
                         f"compression positive (map P = \"-name\" if the code counts tension positive)")
    if P0 is not None and not 1 / PRESSURE_MISMATCH <= P.mean / P0 <= PRESSURE_MISMATCH:
        raise DataError(f"{source}: units that do not fit: the measured <P> = {P.mean:.4g} is {P.mean / P0:.3g} times "
                         f"the imposed pressure = {conditions.given.get('pressure')!r}; give the stress columns' "
                         f"units ([column_units] P, tau) or the pressure in the columns' units")
    I, C, K = _numbers(conditions, P.mean)
    ts = samples["strain"]
    row = {"I": I, "I_err": I * P.error / (2 * P.mean), "C": C, "K": K}
    if P0 is not None:
        row.update(zip(("I_imposed", "C_imposed", "K_imposed"), _numbers(conditions, P0)))
    row.update({"mu": averages["mu"].mean, "mu_err": averages["mu"].error,
                "mu_err_converged": averages["mu"].converged, "P": P.mean, "P_err": P.error})
    for role in OPTIONAL_ROLES:
        if role in averages:
            row[role], row[f"{role}_err"] = averages[role].mean, averages[role].error
    if conditions.e is not None:
        row["e"], row["alpha"] = float(conditions.e), dissipation_coefficient(conditions.e)
    if conditions.mu_p is not None:
        row["mu_p"] = float(conditions.mu_p)
    imposed = (row.get("I_imposed", I), row.get("C_imposed", C), row.get("K_imposed", K))
    homogeneous = bool(assume_homogeneous)
    row.update({
        "W": float(cohesion_energy_number(*imposed)),
        "banding_class": "homogeneous" if homogeneous else "unresolved",
        "homogeneous": bool(homogeneous and window.steady_for("mu")),
        "homogeneity": "assumed by the user (assume_homogeneous): no velocity profile" if homogeneous else
                       "unresolved: a time series holds no velocity profile, which the seed's Delta v needs",
        "steady": bool(window.steady), "steady_decided_by": window.decided_by,
        **{f"steady_{q}": window.steady_for(q) for q in window.quantities},
        "steady_verdict": steady_verdict(window),
        "strain": float(ts.iloc[-1]), "strain_start": float(ts.iloc[window.start]),
        "window_strain": float(ts.iloc[-1] - ts.iloc[window.start]),
        "contact_law": conditions.contact_law, "conversion": conversion_text(conditions, P.mean), "source": source,
    })
    if conditions.N is not None:
        row["N"] = conditions.N
    notes = [w for w in (sparse_warning(series, window, averages["mu"], denser),) if w]
    return Reduction(source, samples, window, averages, conditions, row, tuple(notes))


def reduce_file(path, spec: ReduceSpec) -> tuple[Reduction, dict]:
    """Read, map and reduce one file.  A log's single ``fix deform ... xy erate`` gives the shear rate when
    the map gives none.

    Parameters
    ----------
    path : path-like
        The time-series file.
    spec : ReduceSpec
        The map (a manifest row for `path` overrides its conditions: :meth:`ReduceSpec.for_file`).

    Returns
    -------
    reduction : Reduction
    record : dict
        The file's provenance: its SHA-256, format, meta, the map, the run's conditions as given, the
        conversion, the steady window and its tests, the warnings and the number of samples.

    Raises
    ------
    DataError
        Bad content (:func:`read_series`, :func:`select_samples`, :func:`mapped_samples`,
        :func:`reduce_samples`), several shear rates in the log, or units other than lj for a log that
        echoes no ``units``.
    """
    spec = spec.for_file(path)
    series = read_series(path, spec.format)
    source = str(path)
    frame = select_samples(series, spec)
    defaults = {}
    erates = sorted(set(series.meta.get("erates", [])))
    if "shear_rate" not in spec.run and len(erates) == 1:  # the log's own `fix deform ... xy erate R`
        defaults["shear_rate"] = erates[0]
    elif "shear_rate" not in spec.run and len(erates) > 1:
        raise DataError(f"{source}: the log's fix deform commands set several shear rates {erates}; give "
                         f"shear_rate (the map, --set or a manifest)")
    conditions = spec.conditions(series.meta.get("units"), series.meta.get("dimension"), source=source,
                                 lookup=file_value(series, frame), defaults=defaults)
    if series.format == "lammps-log" and "units" not in series.meta and conditions.units != "lj":
        raise DataError(f"{source}: units that do not fit: the log echoes no `units` command (LAMMPS's default is "
                         f"lj) and the map says units = {conditions.units!r}")
    samples = mapped_samples(frame, spec, conditions, source)
    denser = tuple(str(Path(path).parent / name) for name in series.meta.get("ave_time_files", ()))
    reduction = reduce_samples(samples, conditions, min_window=spec.min_window,
                               assume_homogeneous=spec.assume_homogeneous, source=source, denser=denser)
    if defaults:
        reduction.row["conversion"] += f"; shear_rate from the log's fix deform erate {defaults['shear_rate']:g}"
    if "lammps_version" in series.meta:
        reduction.row["code"] = f"LAMMPS ({series.meta['lammps_version']})"
    w = reduction.window
    record = {"source": source, "sha256": hashlib.sha256(Path(path).read_bytes()).hexdigest(),
              "format": series.format, "file": series.meta,
              "map": {"columns": spec.columns, "column_units": spec.column_units, "runs": spec.runs,
                      "where": spec.where, "min_window": spec.min_window,
                      "assume_homogeneous": spec.assume_homogeneous},
              "run": conditions.given, "conversion": reduction.row["conversion"],
              "steady_window": {"steady": w.steady, "reason": w.reason, "decided_by": w.decided_by, "tests": w.tests,
                                "start_sample": w.start, "stop_sample": w.stop,
                                "verdict": reduction.row["steady_verdict"]},
              "warnings": list(reduction.warnings), "samples": len(samples)}
    return reduction, record


def reduce_files(paths, spec: ReduceSpec, *, on_run=None) -> tuple[pd.DataFrame, list]:
    """Reduce every file of `paths` into one validated table (rheology.table schema) and their records.

    Parameters
    ----------
    paths : sequence of path-like
        The time-series files, each run once.
    spec : ReduceSpec
        The map; with a manifest, every file must have a row in it.
    on_run : callable, optional
        ``on_run(reduction)`` after each file (progress).

    Returns
    -------
    table : pandas.DataFrame
        One validated row per file, in the order of `paths`.
    records : list of dict
        Each file's provenance record (:func:`reduce_file`).

    Raises
    ------
    DataError
        No file given, a file missing from the manifest, the same series given twice, bad content, or two
        rows of the same point (rheology.table.check_unique_rows).
    """
    rows, records, seen = [], [], {}
    if spec.manifest:
        missing = [str(p) for p in paths if str(Path(p).resolve()) not in spec.manifest]
        if missing:
            raise DataError(f"the manifest has no row for {', '.join(missing)}; give every file a row "
                            f"(its column 'file')")
    for path in paths:
        digest = hashlib.sha256(Path(path).read_bytes()).hexdigest() if Path(path).is_file() else path
        if digest in seen:  # the same log twice (two names, or a copy) would count its run twice
            raise DataError(f"{path}: the same time series as {seen[digest]}; each run must be given once")
        seen[digest] = path
        reduction, record = reduce_file(path, spec)
        rows.append(reduction.row)
        records.append(record)
        if on_run is not None:
            on_run(reduction)
    if not rows:
        raise DataError("no time series given to reduce")
    table = check_unique_rows(validate_table(pd.DataFrame(rows), source="the reduced rows"), "the reduced rows")
    return table, records


def write_table(table: pd.DataFrame, records: list, out) -> tuple[Path, Path]:
    """The table (CSV or Parquet, by the suffix of `out`) and its provenance beside it
    (<stem>.provenance.json: the toolkit's provenance and each row's record), written atomically.

    Parameters
    ----------
    table : pandas.DataFrame
        The reduced table (:func:`reduce_files`).
    records : list of dict
        The rows' records.
    out : path-like
        The table file: .csv, .parquet or .pq.

    Returns
    -------
    table_path : pathlib.Path
    provenance_path : pathlib.Path

    Raises
    ------
    ValueError
        `out` has another suffix.
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".csv", ".parquet", ".pq"):
        raise ValueError(f"--save {out}: unknown table format {suffix!r}; allowed: .csv, .parquet")
    (atomic_write_csv if suffix == ".csv" else atomic_write_parquet)(out, table)
    sidecar = out.with_suffix(".provenance.json")
    atomic_write_json(sidecar, {"table": out.name, "provenance": provenance(), "rows": records})
    return out, sidecar
