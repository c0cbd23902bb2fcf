"""``relsph plot`` and the kernel interpolation behind it."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from relsph.cli import main  # noqa: E402
from relsph.config import config_from_dict  # noqa: E402
from relsph.plot import gubser_reference, interpolate  # noqa: E402


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) from the IHDR chunk of a PNG file."""
    data = path.read_bytes()[:24]
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def linear(p: np.ndarray) -> np.ndarray:
    return 1.0 + 2.0 * p[:, 0] - 3.0 * p[:, 1] + (0.5 * p[:, 2] if p.shape[1] > 2 else 0.0)


@pytest.mark.parametrize("volumes", [False, True])
def test_interpolation_reproduces_a_linear_field_2d(volumes: bool) -> None:
    d, h = 0.05, 0.1
    axis = np.arange(-1.0, 1.0 + 1e-9, d)
    xx, yy = np.meshgrid(axis, axis, indexing="ij")
    p = np.stack([xx.ravel(), yy.ravel()], axis=1)
    grid = [np.linspace(-0.6, 0.6, 97), np.linspace(-0.55, 0.65, 83)]  # off the lattice, interior
    volume = np.full(len(p), d * d) if volumes else None
    field, weight = interpolate(p, linear(p), grid, h, 1.0, "milne", volume)
    gx, gy = np.meshgrid(*grid, indexing="ij")
    exact = linear(np.stack([gx.ravel(), gy.ravel()], axis=1)).reshape(gx.shape)
    error = np.max(np.abs(field - exact))
    assert error < 1e-3 * np.ptp(exact)
    if volumes:  # the SPH partition of unity on a lattice
        assert np.max(np.abs(weight - 1.0)) < 1e-3


def test_interpolation_3d_milne_slice_and_edges() -> None:
    d, de, h, he = 0.1, 0.1, 0.2, 0.2
    ax = np.arange(-1.0, 1.0 + 1e-9, d)
    ae = np.arange(-1.0, 1.0 + 1e-9, de)
    xx, yy, ee = np.meshgrid(ax, ax, ae, indexing="ij")
    p = np.stack([xx.ravel(), yy.ravel(), ee.ravel()], axis=1)
    grid = [np.linspace(-0.5, 0.5, 41), np.linspace(-0.5, 0.5, 37), np.array([0.03])]
    field, _ = interpolate(p, linear(p), grid, h, he, "milne")
    gx, gy = np.meshgrid(grid[0], grid[1], indexing="ij")
    exact = 1.0 + 2.0 * gx - 3.0 * gy + 0.5 * 0.03
    assert np.max(np.abs(field[:, :, 0] - exact)) < 1e-3 * np.ptp(exact)
    # far from every particle: blank
    far, weight = interpolate(p, linear(p), [np.array([5.0]), np.array([0.0]), np.array([0.0])], h, he, "milne")
    assert np.isnan(far).all() and weight.max() == 0.0


def gubser_output(tmp_path: Path) -> Path:
    """A synthetic output file: ideal Gubser states at tau = 1 and 1.5 (no engine run needed)."""
    from relsph import _core
    from relsph.ic.analytic import gubser
    from relsph.output import OutputWriter

    cfg = config_from_dict(
        {
            "initial_conditions": {"type": "gubser", "spacing": 0.1, "extent": 3.0},
            "time": {"tau_end": 1.5},
            "output": {"times": [1.5]},
        }
    )
    eos = _core.ConformalEoS(float(cfg.eos.c))
    path = tmp_path / "gubser.h5"
    with OutputWriter(path, config_yaml=cfg.resolved_yaml(), version="test", dimension=2, coordinates="milne") as w:
        for tau in (1.0, 1.5):
            s = gubser(1.0, 1.2, tau, 3.0, 0.1)
            thermo = eos.from_temperature(s.values)
            w.write_snapshot(
                tau,
                {"position": s.position, "u": s.u, "temperature": s.values,
                 **{k: np.asarray(thermo[k]) for k in ("energy_density", "pressure", "entropy_density")}},
            )  # fmt: skip
            w.append_conservation({"tau": tau, "energy": 1.0, "longitudinal_work": 0.0, "momentum": np.zeros(2), "entropy": 1.0})
    return path


def test_plot_command_writes_pngs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = gubser_output(tmp_path)
    out = tmp_path / "pictures"
    code = main(["plot", str(path), "--field", "temperature,ux", "--out", str(out), "--size", "640x480", "--resolution", "60"])
    assert code == 0
    names = sorted(p.name for p in out.glob("*.png"))
    assert names == sorted(f"{kind}_{f}_tau{t}.png" for kind in ("map", "profile") for f in ("temperature", "ux") for t in ("1", "1.5"))
    for p in out.glob("*.png"):
        assert png_size(p) == (640, 480)
    assert capsys.readouterr().out.count(".png") == 8
    assert main(["plot", str(path), "--tau", "1.5", "--out", str(tmp_path / "one")]) == 0
    assert sorted(p.name for p in (tmp_path / "one").glob("*.png")) == ["map_energy_density_tau1.5.png", "profile_energy_density_tau1.5.png"]
    assert png_size(tmp_path / "one" / "map_energy_density_tau1.5.png") == (800, 600)


def test_plot_command_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = gubser_output(tmp_path)
    assert main(["plot", str(path), "--tau", "1.2", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == "relsph: plot: no snapshot at tau = 1.2 (the output has tau = 1, 1.5)"
    assert main(["plot", str(path), "--field", "vorticity", "--out", str(tmp_path)]) == 2
    assert "relsph: plot: no field 'vorticity' in the snapshot" in capsys.readouterr().err
    assert main(["plot", str(path), "--size", "big", "--out", str(tmp_path)]) == 2
    assert "--size must be WIDTHxHEIGHT" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "missing.h5")]) == 2
    assert capsys.readouterr().err.startswith("relsph: output: file not found")


def test_profile_matches_the_gubser_reference(tmp_path: Path) -> None:
    """The y = 0 profile of an exact Gubser state agrees with gubser_reference in the interior."""
    from relsph.output import read_output

    path = gubser_output(tmp_path)
    out = read_output(path)
    snap = out["snapshots"][1]
    cfg = config_from_dict(__import__("yaml").safe_load(out["config"]))
    line = np.linspace(-2.0, 2.0, 81)
    profile, _ = interpolate(snap["position"], snap["temperature"], [line, np.array([0.0])], 0.1, 1.0, "milne")
    ref = gubser_reference(cfg, 1.5, line)
    assert ref is not None and ref["label"] == "ideal Gubser (analytic)"
    assert np.max(np.abs(profile.ravel() / ref["temperature"] - 1.0)) < 2e-3
    assert gubser_reference(config_from_dict({"initial_conditions": {"type": "blob"}, "coordinates": "cartesian"}), 1.0, line) is None


def test_plot_draws_the_freezeout_surface(tmp_path: Path) -> None:
    from relsph.config import config_from_dict
    from relsph.plot import plot_output
    from relsph.run import run_simulation

    cfg = config_from_dict({
        "dimension": 2, "coordinates": "milne",
        "initial_conditions": {"type": "gubser", "spacing": 0.1, "extent": 3.0},
        "time": {"tau_end": 1.8}, "output": {"progress": "off"}, "freezeout": {"temperature": 0.16},
    })
    out = tmp_path / "fo.h5"
    run_simulation(cfg, output=str(out), progress=False)
    written = plot_output(out, out_dir=tmp_path / "png", size=(640, 480))
    surface = [p for p in written if p.name == "freezeout_surface.png"]
    assert surface and surface[0].stat().st_size > 10_000
    import matplotlib.image

    assert matplotlib.image.imread(surface[0]).shape[:2] == (480, 640)
