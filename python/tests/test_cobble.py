"""The Python package against scipy.signal and the files the real clients wrote.

Run from the repository root after `pip install ./python` (or `maturin develop`):
    python -m pytest python/tests
"""
import os

import numpy as np
import pytest
import scipy.signal as ss

import cobble

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
DATA = os.path.join(ROOT, "tests", "data")
MANIFEST = os.path.join(ROOT, "trials", "trials.toml")
BAG = os.path.join(ROOT, "trials", "crafts", "ses35_bag.toml")

SETTINGS = [
    {},
    {"nperseg": 300, "noverlap": 100, "nfft": 512, "window": ("kaiser", 8.0)},
    {"nperseg": 256, "detrend": "linear", "scaling": "spectrum", "average": "median",
     "window": "flattop"},
    {"nperseg": 128, "detrend": False, "window": ("tukey", 0.25)},
    {"nperseg": 200, "window": "hamming", "noverlap": 0},
]


def signals(shape, seed):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(shape)
    y = 0.7 * x + rng.standard_normal(shape) + 3.0
    return x, y


def close(a, b, tol=1e-9):
    """Equal to `tol` relative to the largest magnitude of the reference."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, (a.shape, b.shape)
    scale = np.max(np.abs(b)) if b.size else 1.0
    assert np.max(np.abs(a - b), initial=0.0) <= tol * scale, np.max(np.abs(a - b))


@pytest.mark.parametrize("kw", SETTINGS)
def test_welch_csd_and_coherence_equal_scipy_on_random_input(kw):
    x, y = signals((3, 4096), 1)
    for ours, theirs in [(cobble.welch(x, fs=100.0, **kw), ss.welch(x, fs=100.0, **kw)),
                         (cobble.csd(x, y, fs=100.0, **kw), ss.csd(x, y, fs=100.0, **kw))]:
        close(ours[0], theirs[0])
        close(ours[1], theirs[1])
    kc = {k: v for k, v in kw.items() if k not in ("scaling", "average")}
    f, c = cobble.coherence(x, y, fs=100.0, **kc)
    g, d = ss.coherence(x, y, fs=100.0, **kc)
    close(f, g)
    close(c, d)
    assert np.all((c >= 0) & (c <= 1 + 1e-12))


@pytest.mark.parametrize("axis", [0, 1, -1, -2])
def test_arrays_of_any_shape_along_any_axis_equal_scipy(axis):
    x, y = signals((4, 700, 3), 2) if axis in (1, -2) else signals((600, 2, 5), 3)
    if axis == -1:
        x, y = signals((2, 3, 900), 4)
    for fn in ("welch",):
        ours = getattr(cobble, fn)(x, fs=50.0, nperseg=128, axis=axis)
        theirs = getattr(ss, fn)(x, fs=50.0, nperseg=128, axis=axis)
        close(ours[1], theirs[1])
    close(cobble.csd(x, y, fs=50.0, nperseg=128, axis=axis)[1],
          ss.csd(x, y, fs=50.0, nperseg=128, axis=axis)[1])
    close(cobble.coherence(x, y, fs=50.0, nperseg=128, axis=axis)[1],
          ss.coherence(x, y, fs=50.0, nperseg=128, axis=axis)[1])


def test_broadcasting_and_a_short_record_follow_scipy():
    x, _ = signals((1, 2000), 5)
    _, y = signals((4, 2000), 6)
    close(cobble.csd(x, y, nperseg=256)[1], ss.csd(x, y, nperseg=256)[1])
    short = signals(100, 7)[0]
    with pytest.warns(UserWarning):
        ours = cobble.welch(short)
    with pytest.warns(UserWarning):
        theirs = ss.welch(short)
    close(ours[1], theirs[1])


def test_a_sine_peaks_at_its_power_in_the_spectrum_scaling():
    fs, a = 10_000.0, 20.0
    t = np.arange(100_000) / fs
    x = a * np.sin(2 * np.pi * 300.0 * t)
    f, p = cobble.welch(x, fs=fs, window="flattop", nperseg=1000, scaling="spectrum")
    assert abs(f[np.argmax(p)] - 300.0) < 1e-9
    assert abs(p.max() - a * a / 2) < 1e-3 * a * a / 2


def test_bad_arguments_are_input_errors_with_the_cli_message():
    x = np.zeros(1000)
    with pytest.raises(cobble.InputError, match="window"):
        cobble.welch(x, window="nosuch")
    with pytest.raises(cobble.InputError, match="noverlap"):
        cobble.welch(x, nperseg=100, noverlap=100)
    with pytest.raises(cobble.InputError, match="complex"):
        cobble.welch(x + 1j)
    with pytest.raises(cobble.InputError, match="equal lengths"):
        cobble.csd(x, x[:500])


def test_a_trial_reads_with_its_channels_units_and_metadata():
    t = cobble.read_trial(MANIFEST + "#cal_bag_03")
    assert t.names[:3] == ["acc_bow", "acc_cg", "acc_stern"]
    assert t.fs == 100.0 and len(t) == t.samples.shape[1] > 0
    p_aft = t.channels[t.names.index("p_aft")]
    assert p_aft.unit == "Pa" and p_aft.x_m is not None
    assert t.metadata["speed_kn"] > 0
    a = t.to_numpy()
    assert a.shape == (len(t), len(t.channels))
    df = t.to_pandas()
    assert list(df.columns) == t.names and df.index.name == "time_s"
    assert df.attrs["units"]["p_aft"] == "Pa"
    np.testing.assert_array_equal(df["p_aft"].to_numpy(), t.samples[t.names.index("p_aft")])
    assert abs(df.index[1] - df.index[0] - 0.01) < 1e-12


def test_exclude_and_rename_as_on_the_command_line():
    full = cobble.read_trial(MANIFEST + "#cal_bag_03")
    t = cobble.read_trial(MANIFEST + "#cal_bag_03", exclude=["acc_cg", "acc_stern"],
                          rename={"p_aft": "Dev1/ai0"})
    assert "acc_cg" not in t.names and "acc_stern" not in t.names
    assert "Dev1/ai0" in t.names and "p_aft" not in t.names
    assert len(t.names) == len(full.names) - 2
    np.testing.assert_array_equal(t.samples[t.names.index("Dev1/ai0")],
                                  full.samples[full.names.index("p_aft")])


def test_the_daq_formats_read_to_the_equivalent_csv():
    ref = cobble.read_trial(os.path.join(DATA, "daq", "daq_equivalent.csv"))
    for name in ["nptdms_segmented.tdms", "asammdf_sorted.mf4"]:
        t = cobble.read_trial(os.path.join(DATA, "daq", name))
        assert t.names == ref.names
        np.testing.assert_allclose(t.samples, ref.samples, rtol=1e-12, atol=1e-12)
        assert t.fs == pytest.approx(ref.fs, rel=1e-12)


def test_bad_logs_raise_input_error_naming_the_file():
    bad = os.path.join(DATA, "daq", "bad_tag.tdms")
    with pytest.raises(cobble.InputError, match="bad_tag.tdms"):
        cobble.read_trial(bad)
    with pytest.raises(cobble.InputError, match="no_such_log"):
        cobble.read_trial(os.path.join(DATA, "no_such_log.csv"))


def test_gaps_split_gives_the_runs_and_their_times():
    t = cobble.read_trial(os.path.join(DATA, "daq", "daq_gapped.csv"), gaps="split")
    assert len(t.gaps) == 1 and t.gaps[0]["index"] == 1200
    time = t.time
    assert time[1200] - time[1199] == pytest.approx(2.0 + 1 / t.fs, rel=1e-9)
    assert np.allclose(np.diff(time[:1200]), 1 / t.fs)
    with pytest.raises(cobble.InputError, match="gaps split"):
        cobble.read_trial(os.path.join(DATA, "daq", "daq_gapped.csv"))


def test_the_spectral_matrix_is_the_cli_table_and_agrees_with_welch():
    t = cobble.read_trial(MANIFEST + "#cal_bag_03")
    m = cobble.spectral_matrix(t)
    for col in ["x", "y", "freq_hz", "pxy_re", "pxy_im", "pxy_abs", "pxy_deg", "coherence",
                "unit", "dof", "ci_lo", "ci_hi"]:
        assert col in m.columns, col
    n = len(t.channels)
    assert len(m) == n * (n + 1) // 2 * 257
    auto = m[(m.x == "p_aft") & (m.y == "p_aft")]
    f, p = ss.welch(t.samples[t.names.index("p_aft")], fs=t.fs, nperseg=512)
    close(auto.freq_hz.to_numpy(), f)
    close(auto.pxy_re.to_numpy(), p)
    inside = auto[auto.freq_hz > 0]
    assert np.all((inside.ci_lo < inside.pxy_re) & (inside.pxy_re < inside.ci_hi))
    # the same table from arrays
    arrays = cobble.spectral_matrix(t.samples, fs=t.fs, names=t.names)
    close(arrays.pxy_abs.to_numpy(), m.pxy_abs.to_numpy(), 1e-12)
    assert (arrays.unit == m.unit).all()


def test_a_craft_loads_changes_and_refuses_a_bad_value():
    c = cobble.Craft.load(BAG)
    assert c.values["bag"]["dvc_dpc"] > 0
    d = c.with_values({"bag.dvc_dpc": 6e-4})
    assert d.values["bag"]["dvc_dpc"] == 6e-4
    assert c.values["bag"]["dvc_dpc"] != 6e-4
    with pytest.raises(cobble.InputError, match="no_such"):
        c.with_values({"bag.no_such": 1.0})
    with pytest.raises(cobble.InputError):
        cobble.Craft.load(os.path.join(DATA, "no_such_craft.toml"))


def test_the_model_from_python_gives_spectra_transfer_functions_and_roots():
    c = cobble.Craft.load(BAG)
    rao = c.rao(fmin=0.5, fmax=12.0, df=0.5)
    channels = sorted(set(rao.channel))
    assert len(rao) == len(channels) * 24
    assert np.all(rao["abs"] >= 0) and np.all(np.isfinite(rao["deg"]))
    s = c.simulate(fmin=0.5, fmax=12.0, df=0.5)
    auto = s[s.x == s.y]
    assert sorted(set(auto.x)) == channels
    # an auto-spectrum is real and positive; the single-input model is fully coherent
    assert np.all(np.abs(auto.pxy_im) <= 1e-12 * auto.pxy_abs.max())
    assert np.all(auto.pxy_re > 0)
    assert np.all(np.abs(s.coherence[s.pxy_abs > 0] - 1.0) < 1e-12)
    # S_yy = |H_y|² S_ζ for every channel: the ratio to |H|² is one wave spectrum
    ratios = []
    for ch in channels:
        h2 = rao[rao.channel == ch]["abs"].to_numpy() ** 2
        syy = auto[auto.x == ch].pxy_re.to_numpy()
        ratios.append(syy / h2)
    ratios = np.array(ratios)
    assert np.allclose(ratios, ratios[0], rtol=1e-9), "one sea spectrum behind every channel"
    m = c.modes()
    acoustic = m[m.dominant == "mode 1"]
    assert len(acoustic) == 1 and 4.5 < acoustic.f_n_hz.iloc[0] < 5.8
    assert np.all(m.zeta > 0)
    stiffer = c.with_values({"bag.dvc_dpc": 2 * c.values["bag"]["dvc_dpc"]}).modes()
    moved = stiffer[stiffer.dominant == "mode 1"].f_n_hz.iloc[0]
    assert abs(moved - acoustic.f_n_hz.iloc[0]) > 0.01 * acoustic.f_n_hz.iloc[0]


def test_a_fit_and_a_report_from_python(tmp_path):
    r = cobble.fit(MANIFEST + "#cal_bag_03", BAG, tmp_path / "fit")
    assert r.ok, r.verdict
    truth = 8.0e-4  # the manifest's bag.dvc_dpc of cal_bag_03
    p = next(q for q in r.parameters if q["path"] == "bag.dvc_dpc")
    assert abs(p["value"] - truth) < 0.03 * truth
    assert r.fitted_craft.values["bag"]["dvc_dpc"] == pytest.approx(p["value"], rel=1e-12)
    assert (tmp_path / "fit" / "fit.json").exists()
    changed = cobble.Craft.load(BAG).with_values({"bag.dvc_dpc": 6e-4})
    again = cobble.fit(MANIFEST + "#cal_bag_03", changed, tmp_path / "fit2", free=["bag.dvc_dpc"])
    assert again.values["bag.dvc_dpc"] == pytest.approx(p["value"], rel=0.05)
    out = cobble.report(MANIFEST, tmp_path / "report", jobs=2)
    assert out["trials"] >= 20 and out["failed"] == []
    assert (tmp_path / "report" / "index.html").exists()
    with pytest.raises(cobble.InputError):
        cobble.fit(os.path.join(DATA, "daq", "bad_tag.tdms"), BAG, tmp_path / "fit3")


def test_fit_and_report_take_the_clis_read_and_estimator_options(tmp_path):
    import json

    r = cobble.fit(MANIFEST + "#cal_bag_03", BAG, tmp_path / "fit", free=["bag.dvc_dpc"],
                   starts=1, exclude=["acc_stern"], rename={"acc_cg": "imu_z"},
                   segment_s=10, window="hamming")
    written = json.loads((tmp_path / "fit" / "fit.json").read_text())
    welch = written["estimators"][0][1]
    assert (welch["nperseg"], welch["window"]) == (1000, "Hamming")
    assert "acc_stern" not in written["channels"] and "acc_cg" not in written["channels"]
    # the renamed channel is one the model has no output for: left out, with a note
    assert ["cal_bag_03", ["imu_z"]] in written["left_out"]
    assert r.ok, r.verdict
    with pytest.raises(cobble.InputError, match="nperseg"):
        cobble.fit(MANIFEST + "#cal_bag_03", BAG, tmp_path / "fit2", nperseg=1, starts=1)
    with pytest.raises(cobble.InputError, match="per trial"):
        cobble._cobble.report(MANIFEST, str(tmp_path / "r"), False, 1, None, None, None, [0],
                              True, dict(fs=100.0, group=None, gaps=None, exclude=None,
                                         rename=None, nperseg=None, segment_s=None,
                                         noverlap=None, window=None))
    out = cobble.report(MANIFEST, tmp_path / "report", jobs=1, trials=[1], segment_s=20)
    assert out["failed"] == []
    part = json.loads((tmp_path / "report" / "report.json").read_text())
    assert part["trials"][0]["welch"]["nperseg"] == 2000


def test_a_trial_converts_to_polars_with_time_and_si_columns():
    pl = pytest.importorskip("polars")
    t = cobble.read_trial(MANIFEST + "#cal_bag_03")
    df = t.to_polars()
    assert isinstance(df, pl.DataFrame)
    assert df.columns == ["time_s"] + t.names
    assert df.height == len(t)
    np.testing.assert_array_equal(df["p_aft"].to_numpy(), t.samples[t.names.index("p_aft")])
    np.testing.assert_allclose(df["time_s"].to_numpy(), t.time)
