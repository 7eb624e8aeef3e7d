"""``ves-cosim srms-compare`` (and ``python -m ves_cosim.srms_comparison``): the report's
4.3 comparison as a command, its help, its refusals and its progress over the runs."""
from __future__ import annotations

import re

import pytest

from conftest import ROOT
from ves_cosim import srms_command, srms_comparison as sc
from ves_cosim.cli import main


def _help(argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as info:
        main(argv) if argv[0] == "srms-compare" else sc.main(argv)
    assert info.value.code == 0
    return capsys.readouterr().out


def test_help_describes_every_option_in_both_entries(capsys):
    options = [a for a in srms_command.parser()._actions if a.dest != "help"]
    assert {o for a in options for o in a.option_strings} == {
        "--cases", "--run", "--set", "--variant", "--noise-floor", "--out", "--scenarios", "-q", "--quiet"}
    assert all(a.help and len(a.help) > 20 for a in options)
    for argv in (["srms-compare", "--help"], ["--help"]):
        text = " ".join(_help(argv, capsys).split())
        for a in options:
            assert " ".join(a.help.split()) in text, (argv, a.dest)
        for part in ("writes into --out:", "comparison.md", "exit codes: 0 done; 2", "estimates the time left"):
            assert part in text, (argv, part)
    assert "usage: ves-cosim srms-compare" in _help(["srms-compare", "--help"], capsys)
    assert "usage: python -m ves_cosim.srms_comparison" in _help(["--help"], capsys)


def test_an_unknown_case_is_refused_in_one_line_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["srms-compare", "--cases", "unberth_doss", "unberth_dos", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: unknown case 'unberth_dos'; cases: {', '.join(sc.cases())}"]
    assert not out.exists()


def test_a_set_naming_no_instance_is_refused(tmp_path, capsys):
    assert main(["srms-compare", "--cases", "unberth_doss", "--set", "contoller.x=1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "srms_unberth_doss_ves.toml: --set contoller.x: no instance 'contoller'" in err


@pytest.mark.slow
def test_a_case_with_its_progress_and_output_folder_and_the_readme_row(tmp_path, capsys):
    out = tmp_path / "cmp"
    args = srms_command.parser().parse_args(["--cases", "unberth_doss", "--out", str(out)])   # the command's own
    assert sc.compare_cases(args, progress=True) == 0
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith(f"writing to {out}/\n")
    assert err.rstrip().endswith(f"wrote comparison.md and 2 plots to {out}/")
    # tqdm redraws one line: its states, split at the carriage returns
    states = [s for s in re.split(r"[\r\n]", err) if s.startswith("srms-compare:")]
    assert states[-1].startswith("srms-compare: 100%") and "| 4/4 [" in states[-1]
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d", states[-1])                 # elapsed < remaining
    for label in sc.RUNS:
        assert any(f"unberth_doss: {label}" in s for s in states), label
    assert sorted(p.name for p in out.iterdir()) == ["comparison.md", "unberth_doss_rotation.png",
                                                     "unberth_doss_translation.png"]
    (row,) = [line for line in (out / "comparison.md").read_text().splitlines() if line.startswith("| unberth_doss ")]
    assert row in captured.out
    assert row in (ROOT / "README.md").read_text(encoding="utf-8").splitlines()    # the README's table


def test_the_noise_floor_figures_of_a_ves_whose_only_error_is_the_noise():
    """With the VES the direct motion plus the still run's noise, the RMS difference is the
    floor's RMS (the floor is all there is to it), and the signal-to-noise ratios are the RMS
    of the VES's coordinate over the noise's, over the first 15 s and over the residual."""
    import numpy as np
    time_s = np.arange(0, 35.0 + 1e-9, sc.SAMPLE_S)
    rng = np.random.default_rng(7)
    shape = np.array([1.0, 0.5, 0.3, 0.8, 0.4, 0.2]) * 1e-3
    direct = np.sin(2 * np.pi * 0.4 * time_s)[:, None] * np.exp(-0.02 * time_s)[:, None] * shape
    noise = rng.normal(scale=5e-5, size=direct.shape) * np.array([1.0, 2.0, 1.0, 1.0, 1.0, 3.0])
    ves = direct + noise
    case = sc.Case("synthetic", 2, time_s, ves, ves, direct, direct[::10], direct, floor=noise)
    row = sc.figures(case)
    assert row.floor_rms == pytest.approx(row.rms_difference, rel=1e-12)
    window = time_s <= sc.PEAK_WINDOW_S + 1e-9
    residual = time_s > sc.MOTION_END_S + sc.RESIDUAL_SETTLE_S
    rms = lambda x: np.sqrt(np.mean(x ** 2))  # noqa: E731
    assert row.snr == pytest.approx((rms(ves[window, 0]) / rms(noise[window, 0]),
                                     rms(ves[residual, 0]) / rms(noise[residual, 0])), rel=1e-12)
    assert row.floor_rms[0] == pytest.approx(rms(noise[window, 1]) / np.abs(direct[window, 0]).max(), rel=1e-12)
    assert "SNR 0-15 s, residual | floor RMS t, r |" in sc.table([row])
    assert sc.figures(sc.Case("quiet", 2, time_s, ves, ves, direct, direct[::10], direct)).floor_rms is None
