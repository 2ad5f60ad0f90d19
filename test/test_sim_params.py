"""Vessel-parameter file: loads, and refuses bad keys with a message naming key and value."""

from pathlib import Path

import pytest
import yaml

from usv_interfaces_py.vessel import default_vessel_params_path, load_vessel_params

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / 'config' / 'cybership2.yaml'


def test_loads_spec_coefficients():
    p = load_vessel_params(CONFIG)
    assert p.m == 23.8 and p.Iz == 1.76 and p.xg == 0.046
    assert p.X_uuu == -5.86643 and p.N_vv == 3.95645
    assert p.T_nn_fwd == 3.65034e-3 and p.T_nu_rev == 4.55822e-2
    assert p.scale_lambda == 70.0 and p.n_motors == 2
    assert default_vessel_params_path().samefile(CONFIG)


def _write(tmp_path, data):
    f = tmp_path / 'v.yaml'
    f.write_text(yaml.safe_dump(data))
    return f


@pytest.mark.parametrize('change, words', [
    ({'bogus': 1.0}, ['bogus', 'unknown']),
    ({'m': float('nan')}, ['m', 'nan', 'finite']),
    ({'motor_Ra': -1.0}, ['motor_Ra', '-1.0']),
    ({'X_u': 'fast'}, ['X_u', 'fast']),
])
def test_rejects_bad_entries(tmp_path, change, words):
    data = yaml.safe_load(CONFIG.read_text())
    data.update(change)
    with pytest.raises(ValueError) as err:
        load_vessel_params(_write(tmp_path, data))
    for w in words:
        assert w in str(err.value)


def test_rejects_missing(tmp_path):
    data = yaml.safe_load(CONFIG.read_text())
    del data['n_max']
    with pytest.raises(ValueError, match='n_max: missing'):
        load_vessel_params(_write(tmp_path, data))
