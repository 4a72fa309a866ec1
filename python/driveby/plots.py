"""Plot helpers on matplotlib for what :func:`driveby.load` reads: a map with
the damaged element marked, AUC by channel and passes with intervals, and
the POD curves. Each takes a :class:`driveby.Results`, draws into ``ax``
(a new figure's when None) and returns the Axes. matplotlib is optional:
the helpers import it when called.
"""

import math as _math

import numpy as _np


def _axes(ax):
    if ax is not None:
        return ax
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError("the driveby plot helpers need matplotlib (pip install matplotlib)") \
            from None
    return plt.subplots(figsize=(7, 3.5), layout="constrained")[1]


def _column(table, name):
    """A column of a DataFrame or of a dict of columns, as a numpy array."""
    col = table[name]
    return col.to_numpy() if hasattr(col, "to_numpy") else _np.asarray(col)


def plot_map(results, scenario=0, channel=None, kind="dw", x="time", ax=None):
    """|ΔW| (or |W|) of one scenario's map over time or position and
    frequency, the damaged element marked by white lines as in the CLI's
    pictures.

    Parameters
    ----------
    results : Results
    scenario, channel, kind
        As :meth:`Results.maps`.
    x : {'time', 'position'}
        The horizontal axis: s from the front axle's entry, or m of the
        channel's axle from the entry.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
        With one QuadMesh (the map) and, for a damaged scenario, two white
        vertical lines at the element's ends.
    """
    if x not in ("time", "position"):
        raise ValueError(f"x: {x!r} is not one of 'time', 'position'")
    m = results.maps(scenario, channel, kind=kind)
    ax = _axes(ax)
    mesh = ax.pcolormesh(m[x].values, m["frequency"].values, _np.abs(_np.asarray(m)),
                         shading="nearest", cmap="viridis")
    ax.set_yscale("log")
    ax.set_ylabel("frequency (Hz)")
    ax.set_xlabel("time (s)" if x == "time" else f"position of {m.attrs['channel']} (m)")
    ax.figure.colorbar(mesh, ax=ax, label=f"|{'ΔW' if kind == 'dw' else 'W'}|")
    element = results.result(m.attrs["scenario"]).get("element_m")
    if element:
        speed = results.map_axes(m.attrs["scenario"])["grid"]["speed_m_s"]
        for k, e in enumerate(element):
            # The channel's axle is over x at t = (x + offset) / speed.
            v = e if x == "position" else (e + m.attrs["axle_offset_m"]) / speed
            ax.axvline(v, color="white", lw=1, ls="--",
                       label="damaged element" if k == 0 else None)
        ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"{results.study} {m.attrs['scenario']} ({m.attrs['label']}): "
                 f"{m.attrs['kind']} of {m.attrs['channel']}", fontsize=9)
    return ax


def plot_detection(results, scenario=0, indicator=None, ax=None):
    """AUC against passes K for every channel of a Monte-Carlo scenario, with
    the bootstrap 95 % intervals, and the chance line.

    Parameters
    ----------
    results : Results
        Of a Monte-Carlo study (``montecarlo.csv``).
    scenario : str or int
        Scenario id or index.
    indicator : str, optional
        The tested indicator (default the study's first).
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
        One errorbar container per channel.
    """
    mc = results.montecarlo
    if mc is None:
        raise ValueError(f"{results.path}: no montecarlo.csv: plot_detection needs a "
                         "Monte-Carlo study")
    sid = results._id(scenario)
    ids, ind = _column(mc, "id"), _column(mc, "indicator")
    if indicator is None:
        indicator = ind[0]
    rows = (ids == sid) & (ind == indicator)
    if not rows.any():
        raise ValueError(f"{results.path}: montecarlo.csv has no rows of scenario {sid} and "
                         f"indicator {indicator!r}; indicators: {sorted(set(ind))}")
    ax = _axes(ax)
    channels = _column(mc, "channel")
    k, auc = _column(mc, "passes"), _column(mc, "auc")
    lo, hi = _column(mc, "auc_lo"), _column(mc, "auc_hi")
    for ch in dict.fromkeys(channels[rows]):
        r = rows & (channels == ch)
        o = _np.argsort(k[r])
        kk, a = k[r][o].astype(float), auc[r][o].astype(float)
        # A percentile interval need not hold its point estimate: clip at 0.
        err = _np.maximum(0.0, [a - lo[r][o].astype(float), hi[r][o].astype(float) - a])
        ax.errorbar(kk, a, yerr=err, marker="o", capsize=3, label=ch)
    ax.axhline(0.5, color="0.5", lw=0.8, ls=":", label="chance")
    ax.set_xscale("log", base=2)
    ax.set_xlabel("passes K")
    ax.set_ylabel("AUC (95 % bootstrap interval)")
    ax.set_ylim(0, 1.02)
    label = next(s["label"] for s in results.manifest["scenarios"] if s["id"] == sid)
    ax.set_title(f"{results.study} {sid} ({label}): {indicator}", fontsize=9)
    ax.legend(fontsize=8)
    return ax


def _link(method):
    if method.endswith("logit"):
        return lambda z: 1.0 / (1.0 + _np.exp(-z))
    from math import erf

    return _np.vectorize(lambda z: 0.5 * (1.0 + erf(z / _math.sqrt(2.0))))


def _where(table, where):
    """Rows of `table` whose columns equal `where`'s values (compared as text)."""
    n = len(_column(table, next(iter(table.keys() if isinstance(table, dict) else table.columns))))
    keep = _np.ones(n, dtype=bool)
    for key, value in (where or {}).items():
        if key not in (table if isinstance(table, dict) else table.columns):
            raise ValueError(f"where: no column {key!r}")
        col = _column(table, key)
        keep &= _np.array([str(v) == str(value) for v in col])
    return keep


def plot_pod(results, channel=None, indicator=None, passes=None, where=None, ax=None):
    """POD(a) = F((ln a − μ)/σ) of every model ``pod.csv`` fitted for one
    (channel, indicator, K), with a90/95 as a vertical line and each
    scenario's empirical PD with its interval.

    Parameters
    ----------
    results : Results
        Of a study that wrote ``pod.csv``.
    channel, indicator, passes : optional
        Which POD (default the first row's).
    where : dict, optional
        Values of the other swept keys that tell PODs apart (e.g.
        ``{'road': 'A'}``), compared as text.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
        One line per fitted model (F logistic for ``hitmiss-logit``, Φ
        otherwise), its a90/95 line, and the empirical PD as an errorbar
        container.

    Raises
    ------
    ValueError
        Where ``pod.csv`` gives no POD for that choice: its ``status``.
    """
    pod = results.pod
    if pod is None:
        raise ValueError(f"{results.path}: no pod.csv (a Monte-Carlo study sweeping severity "
                         "over at least 4 non-zero values writes one)")
    ch, ind, k = _column(pod, "channel"), _column(pod, "indicator"), _column(pod, "passes")
    channel = ch[0] if channel is None else channel
    indicator = ind[0] if indicator is None else indicator
    passes = k[0] if passes is None else passes
    rows = (ch == channel) & (ind == indicator) & (k == passes) & _where(pod, where)
    if not rows.any():
        raise ValueError(f"{results.path}: pod.csv has no row for channel {channel!r}, "
                         f"indicator {indicator!r}, K = {passes}")
    mu, sigma = _column(pod, "mu")[rows], _column(pod, "sigma")[rows]
    methods, status = _column(pod, "method")[rows], _column(pod, "status")[rows]
    a9095 = _column(pod, "a90_95")[rows]
    fitted = [i for i in range(len(mu)) if _np.isfinite(float(mu[i]))
              and _np.isfinite(float(sigma[i])) and float(sigma[i]) > 0]
    if not fitted:
        raise ValueError(f"{results.path}: no POD for {channel} {indicator} K = {passes}: "
                         + "; ".join(sorted(set(str(s) for s in status))))
    ax = _axes(ax)
    mc = results.montecarlo
    top = float(_np.nanmax(_column(mc, "severity").astype(float))) if mc is not None else 1.0
    a = _np.geomspace(top / 100, min(1.0, 1.5 * top), 300)
    for i in fitted:
        z = (_np.log(a) - float(mu[i])) / float(sigma[i])
        (line,) = ax.plot(a, _link(str(methods[i]))(z), label=str(methods[i]))
        if _np.isfinite(float(a9095[i])):
            ax.axvline(float(a9095[i]), color=line.get_color(), ls="--", lw=0.8)
    # The empirical PD of each scenario (montecarlo.csv), as a check.
    if mc is not None:
        r = ((_column(mc, "channel") == channel) & (_column(mc, "indicator") == indicator)
             & (_column(mc, "passes") == passes) & _where(mc, where))
        s = _column(mc, "severity")[r].astype(float)
        pd_, lo, hi = (_column(mc, c)[r].astype(float) for c in ("pd", "pd_lo", "pd_hi"))
        keep = s > 0
        yerr = _np.maximum(0.0, [pd_[keep] - lo[keep], hi[keep] - pd_[keep]])
        ax.errorbar(s[keep], pd_[keep], yerr=yerr,
                    fmt="ko", ms=3, capsize=2, label="empirical PD")
    ax.set_xscale("log")
    ax.set_xlabel("severity a (fraction of EJ lost)")
    ax.set_ylabel("POD")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"{results.study}: POD of {channel} {indicator}, K = {passes} "
                 "(dashed: a90/95)", fontsize=9)
    ax.legend(fontsize=8)
    return ax
