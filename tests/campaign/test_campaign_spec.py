"""Campaign files: each refusal exits 2 with one line naming the key, before anything runs."""

from __future__ import annotations

import pytest

from fri_mpc.campaign import load_spec
from fri_mpc.cli import main
from fri_mpc.errors import ConfigError

BAD = [
    # (what is appended to [campaign.sample] / how the file is changed, the key the message must name)
    ('"disturbance.push_force_kN" = { uniform = [0.0, 1.0] }', "campaign.sample.disturbance.push_force_kN"),
    ('"nosection.key" = { uniform = [0.0, 1.0] }', "campaign.sample.nosection.key"),
    ('"model.mass_error_fraction" = { uniform = [0.2, 0.2] }', "campaign.sample.model.mass_error_fraction.uniform"),
    ('"model.mass_error_fraction" = { uniform = [0.3, -0.2] }', "campaign.sample.model.mass_error_fraction.uniform"),
    ('"model.mass_error_fraction" = { normal = [0.0, 0.1], bounds = [0.1, 0.1] }', "campaign.sample.model.mass_error_fraction.bounds"),
    ('"model.mass_error_fraction" = { normal = [0.0, 0.0] }', "campaign.sample.model.mass_error_fraction.normal"),
    ('"sensor.noise_com_m" = { loguniform = [0.0, 0.001] }', "campaign.sample.sensor.noise_com_m.loguniform"),
    ('"sensor.noise_com_m" = { choice = [] }', "campaign.sample.sensor.noise_com_m.choice"),
    ('"sensor.noise_com_m" = { uniform = [0.0, 1.0], choice = [0.1] }', "campaign.sample.sensor.noise_com_m"),
    ('"sensor.noise_com_m" = { triangular = [0.0, 1.0] }', "campaign.sample.sensor.noise_com_m = {'triangular'"),
    ('"disturbance.step_time_s" = { unifrom = [0.0, 1.0] }', "campaign.sample.disturbance.step_time_s = {'unifrom'"),
    # the schema caps sensor.noise_com_m at 1 m and mass_error_fraction at -0.9: the upper/lower extremes are refused
    ('"sensor.noise_com_m" = { uniform = [0.0, 2.0] }', "campaign.sample.sensor.noise_com_m"),
    ('"model.mass_error_fraction" = { uniform = [-1.0, 0.0] }', "campaign.sample.model.mass_error_fraction"),
    # an unbounded normal is checked at mean +/- 5 std: 0.1 + 5 * 0.3 > 1 m
    ('"sensor.noise_com_m" = { normal = [0.1, 0.3] }', "campaign.sample.sensor.noise_com_m"),
    ('"plant.contact" = { choice = ["ideal", "sticky"] }', "campaign.sample.plant.contact"),
    ('"plant.initial_com_m" = { uniform = [0.0, 0.01] }', "campaign.sample.plant.initial_com_m.uniform"),
    ('"plant.mass_kg" = { x = { uniform = [1.0, 2.0] } }', "campaign.sample.plant.mass_kg"),
    ('"controller.name" = { choice = ["sfc"] }', "campaign.sample.controller.name"),
]


@pytest.mark.parametrize("extra, key", BAD)
def test_bad_distribution_refused_naming_the_key(tmp_path, capsys, write_campaign, extra, key):
    """exit 2, one line on stderr naming the key; the output folder is not even created."""
    path = write_campaign(tmp_path, extra=extra)
    out = tmp_path / "out"
    rc = main(["campaign", str(path), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and key in err, err
    assert not out.exists()


@pytest.mark.parametrize("edit, key", [
    (("samples = 4", "samples = 0"), "campaign.samples"),
    (("samples = 4", "samples = -3"), "campaign.samples"),
    (("samples = 4", "samples = 2.5"), "campaign.samples"),
    (('controllers = ["sfc"]', 'controllers = ["sfc", "lqr_magic"]'), "campaign.controllers"),
    (('controllers = ["sfc"]', "controllers = []"), "campaign.controllers"),
    (("seed = 11", "seed = 11\nworkers = 4"), "campaign.workers"),
    (("seed = 11", 'seed = 11\nbase2 = "x"'), "campaign.base2"),
    (('"plant.contact" = "rigid_foot"', '"plant.contact" = "rigid"'), "campaign.fixed"),
    (('"plant.contact" = "rigid_foot"', '"plant.colour" = "red"'), "campaign.fixed.plant.colour"),
])
def test_bad_campaign_table_refused(tmp_path, capsys, write_campaign, edit, key):
    path = write_campaign(tmp_path)
    old, new = edit
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    rc = main(["campaign", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and key in err, err


@pytest.mark.parametrize("argv, key", [
    (["--samples", "0"], "--samples"),
    (["--controllers", "sfc,nope"], "--controllers"),
    (["--workers", "0"], "--workers"),
    (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler"),  # a scheduler without --engine dask
    (["--engine", "dask", "--tls-ca-file", "/nonexistent/ca.pem", "--tls-cert", "x", "--tls-key", "y"], "--tls-ca-file"),
    (["--engine", "dask", "--tls-ca-file", __file__], "--tls-cert"),
])
def test_bad_command_line_refused(tmp_path, capsys, write_campaign, argv, key):
    path = write_campaign(tmp_path)
    rc = main(["campaign", str(path), "--out", str(tmp_path / "out"), "--quiet", *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and key in err, err


def test_output_folder_that_is_a_file_refused(tmp_path, capsys, write_campaign):
    path = write_campaign(tmp_path)
    blocker = tmp_path / "out"
    blocker.write_text("not a folder")
    rc = main(["campaign", str(path), "--out", str(blocker), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "--out" in err and len(err.splitlines()) == 1


def test_existing_campaign_needs_resume(tmp_path, write_campaign):
    """A folder that already holds tasks.jsonl is not overwritten without --resume."""
    path = write_campaign(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    (out / "tasks.jsonl").write_text("{}\n")
    with pytest.raises(ConfigError, match="--resume"):
        from fri_mpc.campaign import run_campaign

        run_campaign(path, out=out, progress=False)


def test_nested_and_quoted_dotted_keys_read_alike(tmp_path, write_campaign):
    """[campaign.sample] accepts "section.key" and section.key (a nested TOML table): same spec."""
    a = load_spec(write_campaign(tmp_path, extra='"sensor.noise_com_m" = { uniform = [0.0, 0.002] }', name="a"))
    b = load_spec(write_campaign(tmp_path, extra="sensor.noise_com_m = { uniform = [0.0, 0.002] }", name="b"))
    assert a.distributions == b.distributions
    assert "sensor.noise_com_m" in [d.key for d in a.distributions]


def test_shipped_campaign_file_is_valid():
    """configs/campaign_push.toml: four controllers, 2000 samples, the six sampled keys of the issue."""
    from pathlib import Path

    spec = load_spec(Path(__file__).resolve().parents[2] / "configs" / "campaign_push.toml")
    assert spec.controllers == ("sfc", "sfc_ude", "preview_ude", "mpc_ude")
    assert spec.samples == 2000 and spec.total_tasks == 8000
    assert {d.key for d in spec.distributions} == {
        "disturbance.push_force_N", "disturbance.push_direction_rad", "disturbance.push_start_s",
        "disturbance.push_duration_s", "model.mass_error_fraction", "sensor.noise_com_m"}
    assert dict(spec.fixed)["plant.contact"] == "rigid_foot"


def test_tls_files_need_a_remote_scheduler(tmp_path, capsys, write_campaign):
    """TLS files on the command line with the local engine (or an embedded cluster) are refused, naming the flag."""
    path = write_campaign(tmp_path)
    pem = str(path)  # any existing file passes the existence check
    for engine in ("local", "dask"):
        rc = main(["campaign", str(path), "--engine", engine, "--tls-ca-file", pem, "--tls-cert", pem, "--tls-key", pem,
                   "--out", str(tmp_path / "out"), "--quiet"])
        err = capsys.readouterr().err.strip()
        assert rc == 2 and "--tls-ca-file" in err and len(err.splitlines()) == 1, err


def test_campaign_file_tls_section(tmp_path, write_campaign):
    """[campaign.tls] names three existing files; a missing one is refused naming its key."""
    path = write_campaign(tmp_path)
    text = path.read_text()
    path.write_text(text + f'\n[campaign.tls]\nca_file = "{path}"\ncert_file = "{path}"\nkey_file = "{path}"\n')
    assert load_spec(path).tls.ca_file == str(path.resolve())
    path.write_text(text + f'\n[campaign.tls]\nca_file = "{path}"\ncert_file = "nope.pem"\nkey_file = "{path}"\n')
    with pytest.raises(ConfigError, match="campaign.tls.cert_file"):
        load_spec(path)


def test_a_directory_named_like_a_campaign_is_refused(tmp_path, capsys):
    """``mkdir d.toml && fri-mpc campaign d.toml``: one line, exit 2 (it raised IsADirectoryError)."""
    (tmp_path / "d.toml").mkdir()
    rc = main(["campaign", str(tmp_path / "d.toml"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "not a directory" in err, err


@pytest.mark.parametrize("out", ["/proc/fri-mpc-x", "/sys/fri-mpc-x", ""])
def test_output_folder_that_cannot_be_made_is_refused(out, tmp_path, capsys, write_campaign):
    """``--out /proc/x`` (FileNotFoundError), ``/sys/x`` (PermissionError) and ``''``: one line naming --out, exit 2.

    Both system folders refuse a new folder even to root, which is what the
    refusal is about; on a system without them the check still refuses (a
    missing parent is created only under a writable ancestor: ``/`` is not
    writable to other users, and root is refused by the kernel).
    """
    rc = main(["campaign", str(write_campaign(tmp_path)), "--out", out, "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "--out" in err, err


def test_an_empty_out_is_refused_by_the_rule_fri_mpc_run_uses(tmp_path, capsys, write_campaign):
    """One folder rule for run, bench and campaign (fri_mpc.io.check_output_dir): the same line for ``--out ''``."""
    from fri_mpc.errors import ConfigError
    from fri_mpc.io import check_output_dir

    with pytest.raises(ConfigError) as exc:
        check_output_dir("", "--out")
    rc = main(["campaign", str(write_campaign(tmp_path)), "--out", "", "--quiet"])
    assert rc == 2 and str(exc.value) in capsys.readouterr().err


def test_a_packaged_campaign_is_found_by_name():
    """``fri-mpc campaign campaign_push``: the packaged file, the same spec as the path in configs/."""
    from pathlib import Path

    by_name = load_spec("campaign_push")
    by_path = load_spec(Path(__file__).resolve().parents[2] / "configs" / "campaign_push.toml")
    assert by_name.path.name == "campaign_push.toml" and by_name.base_digest == by_path.base_digest
    assert by_name.distributions == by_path.distributions and by_name.fixed == by_path.fixed
    with pytest.raises(ConfigError, match="campaign_push_mujoco"):  # an unknown name lists the packaged ones
        load_spec("campaign_nosuch")


def test_resume_with_another_campaign_file_is_refused(tmp_path, capsys, write_campaign):
    """A folder keeps its campaign file; --resume with a file that defines other tasks is refused, one line.

    The same file with more samples (or other controllers) resumes: those only add tasks.
    """
    first = write_campaign(tmp_path, samples=1, duration_s=0.3, name="first")
    out = tmp_path / "out"
    assert main(["campaign", str(first), "--out", str(out), "--quiet", "--no-figures"]) == 0
    other = write_campaign(tmp_path, samples=1, duration_s=0.4, name="other")  # another fixed duration
    before = (out / "tasks.jsonl").read_text()
    rc = main(["campaign", str(other), "--out", str(out), "--resume", "--quiet", "--no-figures"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "--resume" in err, err
    assert (out / "tasks.jsonl").read_text() == before  # nothing appended
    assert main(["campaign", str(first), "--samples", "2", "--out", str(out), "--resume", "--quiet", "--no-figures"]) == 0
    assert len((out / "tasks.jsonl").read_text().splitlines()) == 2
