"""driveby.load on the shipped Fig. 3 study: the ΔW row nearest the
half-car's 2 Hz by the front axle's position, each span's damaged
element shaded in its colour. Writes docs/img/python-load-fig03.png (the README's Python picture).

    driveby run studies/fig03-span.toml --out out/fig03-span
    python python/examples/load_fig03.py out/fig03-span docs/img/python-load-fig03.png

Needs pandas, xarray and matplotlib.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import driveby  # noqa: E402

out, png = sys.argv[1], sys.argv[2]
r = driveby.load(out)
fig, ax = plt.subplots(figsize=(7, 3.2))
for sid in r.scenarios:
    dw = r.maps(sid, "axle1").sel(frequency=2.0, method="nearest")
    (line,) = dw.plot(x="position", ax=ax, label=f"{dw.attrs['label']} m", lw=1)
    a, b = r.result(sid)["element_m"]  # the damaged element at L/2 (m)
    ax.axvspan(a, b, color=line.get_color(), alpha=0.3)
ax.set_title(f"{r.study}: ΔW of axle 1 at {float(dw.frequency):.2f} Hz (driveby.load)")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(png, dpi=110)
