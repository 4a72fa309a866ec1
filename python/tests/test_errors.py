"""Bad input raises ValueError (or TypeError) with the CLI's one-line
"invalid NAME = VALUE: ALLOWED" message; nothing panics through to Python."""
import numpy as np
import pytest

import driveby

X = np.sin(np.arange(64) * 0.3)


@pytest.mark.parametrize("kwargs,needle", [
    (dict(scales=[-1.0]), "invalid scale = -1"),
    (dict(scales=[0.0]), "invalid scale = 0"),
    (dict(scales=[np.inf]), "invalid scale = inf"),
    (dict(scales=[np.nan]), "invalid scale = NaN"),
    (dict(scales=[0.05]), "too small"),
    (dict(scales=[0.08], wavelet="gaus1"), "too small"),
    (dict(scales=[1e12]), "at most"),
    (dict(scales=[]), "invalid scales"),
    (dict(scales=[[1.0, 2.0]]), "invalid scales"),
    (dict(scales=[1.0], wavelet="cgau1"), "invalid wavelet = cgau1"),
    (dict(scales=[1.0], wavelet="gaus9"), "gaus8"),
    (dict(scales=[1.0], precision=0), "invalid precision = 0"),
    (dict(scales=[1.0], precision=21), "1 … 20"),
    (dict(scales=[1.0], method="auto"), "invalid method"),
    (dict(scales=[1.0], backend="tpu"), "invalid backend"),
    (dict(scales=[1.0], axis=1), "invalid axis = 1"),
    (dict(scales=[1.0], axis=-2), "invalid axis = -2"),
])
def test_cwt_value_errors(kwargs, needle):
    with pytest.raises(ValueError) as e:
        driveby.cwt(X, **kwargs)
    msg = str(e.value)
    assert needle in msg, msg
    assert "\n" not in msg


def test_cwt_data_errors():
    bad = X.copy()
    bad[5] = np.nan
    with pytest.raises(ValueError, match="sample 5"):
        driveby.cwt(bad, [1.0])
    with pytest.raises(ValueError, match="empty signal"):
        driveby.cwt(np.zeros(0), [1.0])
    with pytest.raises(ValueError, match="invalid data"):
        driveby.cwt(np.float64(3.0), [1.0])


def test_cwt_type_errors():
    with pytest.raises(TypeError, match="invalid wavelet"):
        driveby.cwt(X, [1.0], 3)
    with pytest.raises(TypeError, match="invalid precision"):
        driveby.cwt(X, [1.0], precision=10.5)
    with pytest.raises(TypeError, match="invalid scales"):
        driveby.cwt(X, ["a"])


def test_modes_simulate_run_errors(tmp_path):
    with pytest.raises(ValueError, match="invalid --count = 0"):
        driveby.modes(count=0)
    with pytest.raises(ValueError, match="--bridge"):
        driveby.modes(bridge="99")
    with pytest.raises(ValueError, match=r"invalid --speed = -1"):
        driveby.simulate(speed=-1.0)
    with pytest.raises(ValueError, match="--vehicle"):
        driveby.simulate(vehicle="bicycle")
    with pytest.raises(ValueError, match="unexpected argument"):
        driveby.simulate(wheels=3)
    # A list repeats the option (issue 28); a non-repeatable one says so.
    with pytest.raises(ValueError, match="--speed.*cannot be used multiple times"):
        driveby.simulate(speed=[1, 2])
    with pytest.raises(TypeError):
        driveby.simulate(out="x.csv")
    with pytest.raises(OSError):
        driveby.run(tmp_path / "missing.toml", out=tmp_path / "o")
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[transform]\nwavelet = "cmor"\n')
    with pytest.raises(ValueError, match="transform.wavelet"):
        driveby.run(bad, out=tmp_path / "o2", backend="cpu")
    # A complex wavelet is valid for driveby.cwt but not for a study's maps.
    bad.write_text('name = "bad"\n[transform]\nwavelet = "cmor1.5-1.0"\n')
    with pytest.raises(ValueError, match="transform.wavelet.*real wavelet"):
        driveby.run(bad, out=tmp_path / "o3", backend="cpu")
