"""Output files: checked before the work, written atomically, with the right mode.

Every command that writes (example, example-logs, demo, fixed-ratio, shift-curve, compare,
simulate, gearbox, calibrate) must answer a bad output path with exit 2 and a message that
names the option and the path, before it computes anything, and must leave nothing behind.
"""

from __future__ import annotations

import errno
import os
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from cvtlab.atomic import atomic_folder, atomic_path, write_text
from cvtlab.cli.main import main
from cvtlab.errors import OutputError
from cvtlab.examples import example_logs

LOG = str(example_logs() / "8-6-24-tune1-2.log")

#: (command line with OUT where the output path goes, option named in the error)
WRITERS = [
    (["example", "baja-gx9-ch440", "-o", "OUT.toml"], "-o"),
    (["fixed-ratio", "baja-gx9-ch440", "--csv", "OUT.csv"], "--csv"),
    (["fixed-ratio", "baja-gx9-ch440", "--plot", "OUT.png"], "--plot"),
    (["shift-curve", "baja-gx9-ch440", "--csv", "OUT.csv"], "--csv"),
    (["shift-curve", "baja-gx9-ch440", "--force-map", "OUT.png"], "--force-map"),
    (["compare", "baja-gx9-ch440", "--set-b", "secondary.helix_angle=34 deg", "--plot",
      "OUT.png"], "--plot"),
    (["simulate", "baja-gx9-ch440", "--duration", "2 s", "--csv", "OUT.csv"], "--csv"),
    (["gearbox", "baja-gx9-ch440", "--plot", "OUT.png"], "--plot"),
    (["calibrate", "baja-gx9-ch440", LOG, "--fit", "belt.friction", "-o", "OUT.toml"], "-o"),
    (["example-logs", "-o", "OUT"], "-o"),
    (["demo", "-o", "OUT"], "-o"),
]


def _argv(argv, out):
    return [a.replace("OUT", str(out)) if "OUT" in a else a for a in argv]


@pytest.mark.parametrize("argv, option", WRITERS, ids=[" ".join(w[0][:2]) for w in WRITERS])
def test_output_in_a_missing_folder(argv, option, tmp_path, capsys):
    out = tmp_path / "no-such-folder" / "out"
    assert main(_argv(argv, out)) == 2
    err = capsys.readouterr().err
    assert option in err and "does not exist" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv, option", WRITERS, ids=[" ".join(w[0][:2]) for w in WRITERS])
def test_output_folder_not_writable(argv, option, tmp_path, capsys, monkeypatch):
    # the tests may run as root, who can write anywhere: the permission test is the one a
    # normal user's shell makes, os.access
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda path, mode, **kw: False if Path(path) == tmp_path
                        else real_access(path, mode, **kw))
    assert main(_argv(argv, tmp_path / "out")) == 2
    err = capsys.readouterr().err
    assert option in err and "permission" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv, option", [w for w in WRITERS if w[1] != "-o" or "OUT" in
                                          w[0][-1] and "." in w[0][-1]],
                         ids=lambda w: str(w)[:30])
def test_output_path_that_is_a_folder(argv, option, tmp_path, capsys):
    folder = tmp_path / "out.csv"
    folder.mkdir()
    argv = [a.replace("OUT.csv", str(folder)).replace("OUT.png", str(folder))
            .replace("OUT.toml", str(folder)) for a in argv]
    code = main(argv)
    err = capsys.readouterr().err
    if argv[0] == "example":  # a folder is where the example goes
        assert code == 0
        return
    assert code == 2 and "folder" in err and option in err
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize("command", ["example-logs", "demo"])
def test_folder_output_that_is_a_file(command, tmp_path, capsys):
    existing = tmp_path / "baja.toml"
    existing.write_text("keep me")
    assert main([command, "-o", str(existing)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert existing.read_text() == "keep me"


def test_full_disk_leaves_no_partial_file(tmp_path, capsys, monkeypatch):
    target = tmp_path / "launch.csv"
    target.write_text("old run\n")

    def full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Path, "write_text", full)
    assert main(["simulate", "baja-gx9-ch440", "--duration", "1 s", "--csv", str(target)]) == 2
    assert "disk is full" in capsys.readouterr().err
    monkeypatch.undo()
    assert target.read_text() == "old run\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["launch.csv"]


def test_demo_on_a_full_disk_leaves_no_half_filled_folder(tmp_path, capsys, monkeypatch):
    real = Path.write_text
    written = []

    def fills_up(self, *args, **kwargs):
        written.append(self.name)
        if len(written) > 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", fills_up)
    assert main(["demo", "-o", str(tmp_path / "demo")]) == 2
    err = " ".join(capsys.readouterr().err.split())
    # the message names the file in the folder asked for, not the hidden staging folder
    assert "disk is full" in err and f"{tmp_path / 'demo'}/" in err and "/.demo." not in err
    assert list(tmp_path.iterdir()) == []  # no target, no staging folder


def test_new_files_honour_the_umask_and_overwrites_keep_the_mode(tmp_path):
    old = os.umask(0o022)
    try:
        fresh = write_text(tmp_path / "new.txt", "a")
        assert stat.S_IMODE(fresh.stat().st_mode) == 0o644
        kept = tmp_path / "kept.txt"
        kept.write_text("b")
        os.chmod(kept, 0o640)
        write_text(kept, "c")
        assert stat.S_IMODE(kept.stat().st_mode) == 0o640 and kept.read_text() == "c"
        with atomic_folder(tmp_path / "folder") as staging:
            (staging / "x.txt").write_text("x")
        assert stat.S_IMODE((tmp_path / "folder" / "x.txt").stat().st_mode) == 0o644
    finally:
        os.umask(old)


def test_writing_through_a_symlink_keeps_the_link(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"


def test_a_failure_inside_the_writer_removes_the_temporary_file(tmp_path):
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "x.png") as tmp:
        tmp.write_text("half")
        raise RuntimeError("plot failed")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(OutputError, match="is a folder"):
        write_text(tmp_path, "x")


def test_sigterm_mid_write_cleans_up(tmp_path):
    script = textwrap.dedent(f"""
        import os, signal
        from cvtlab.cli.main import _exit_on_sigterm
        from cvtlab.atomic import atomic_path
        _exit_on_sigterm()
        with atomic_path({str(tmp_path / 'out.csv')!r}) as tmp:
            tmp.write_text("half a file")
            os.kill(os.getpid(), signal.SIGTERM)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 143, done.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("count", ["0", "-1"])
def test_calibrate_max_evaluations_must_be_positive(count, tmp_path, capsys):
    assert main(["calibrate", "baja-gx9-ch440", LOG, "--fit", "belt.friction",
                 "--max-evaluations", count, "-o", str(tmp_path / "c.toml")]) == 2
    assert "--max-evaluations" in capsys.readouterr().err
